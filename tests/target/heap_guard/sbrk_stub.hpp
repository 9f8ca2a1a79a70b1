// The one newlib system call malloc needs, as a stub, so that a heap-guard probe's link can fail
// only because of the heap ASSERTs (never because of an unrelated undefined symbol).
// Included by exactly one file per probe image.
#pragma once

#include <cstddef>

extern "C" __attribute__((used)) void* _sbrk(std::ptrdiff_t) { return reinterpret_cast<void*>(-1); }
