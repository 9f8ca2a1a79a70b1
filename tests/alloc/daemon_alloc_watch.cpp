// beltforced_alloc_watch = beltforced + the allocation counter (alloc_hook.hpp). beltforced's main
// calls these two weak hooks when they are linked in (boards/linux-rt/main.cpp): counting starts
// once Daemon::start() has opened everything and stops when run() returns, so the count is what the
// serving loop allocated: robot packets, CAN traffic, SDO writes, status prints, the safe stop.
// The vcan suite (BeltforcedOverVcan.NothingAllocatesWhileServing) reads the printed line.
#include <cstdio>

#include "tests/alloc/alloc_hook.hpp"

extern "C" void bf_alloc_watch_start() {
  bf::alloc::Counts proof;
  if (!bf::alloc::self_check(&proof)) std::printf("alloc-watch: hook not live (%zu malloc, %zu new)\n", proof.mallocs, proof.news);
  bf::alloc::start();
}

extern "C" void bf_alloc_watch_report() {
  bf::alloc::stop();
  const bf::alloc::Counts c = bf::alloc::counts();
  std::printf("alloc-watch: while serving: malloc=%zu new=%zu free=%zu\n", c.mallocs, c.news, c.frees);
  std::fflush(stdout);
}
