// The newlib system calls that malloc (_sbrk) and libstdc++'s operator new (abort -> _exit,
// _kill, _getpid) need, as stubs, so that a heap-guard probe's link can fail only because of
// the heap ASSERTs, never because of an unrelated undefined symbol. Included by exactly one
// file per probe image.
#pragma once

#include <cstddef>

extern "C" {
__attribute__((used)) void* _sbrk(std::ptrdiff_t) { return reinterpret_cast<void*>(-1); }
__attribute__((used, noreturn)) void _exit(int) { __builtin_trap(); }
__attribute__((used)) int _kill(int, int) { return -1; }
__attribute__((used)) int _getpid() { return 1; }
}
