// A process-wide heap allocation counter (alloc_hook.cpp): linking that file into an executable
// interposes malloc, calloc, realloc, free, aligned_alloc, posix_memalign, memalign and operator
// new/delete for every caller in the process (our code, libstdc++, libc), counting while on and
// forwarding to glibc's __libc_* entry points. Counters are atomic: any thread is counted.
// Not under sanitizers: ASan owns malloc.
#pragma once

#include <cstddef>

namespace bf::alloc {

struct Counts {
  std::size_t mallocs = 0, news = 0, frees = 0;
};

void start();  // zero the counts and count from now on
void stop();
Counts counts();
// One deliberate malloc and one deliberate new, counted exactly once each (and their two frees):
// proves the hook is live in this executable. Leaves counting off.
bool self_check(Counts* seen);

}  // namespace bf::alloc
