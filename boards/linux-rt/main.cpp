// beltforced: the force-control coprocessor as a Linux (PREEMPT_RT) daemon. See docs/linux-rt.md.
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "boards/linux-rt/daemon.hpp"
#include "boards/linux-rt/options.hpp"
#include "boards/linux-rt/rt_setup.hpp"
#include "bf_build_id.hpp"

// Defined only in beltforced_alloc_watch (tests/alloc/daemon_alloc_watch.cpp): the allocation
// counter around the serving loop. Weak: null in beltforced itself.
extern "C" __attribute__((weak)) void bf_alloc_watch_start();
extern "C" __attribute__((weak)) void bf_alloc_watch_report();

int main(int argc, char** argv) {
  using namespace bf::linuxrt;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  Options opt;
  const ParseResult pr = parse_options(std::vector<std::string>(argv + 1, argv + argc), opt);
  if (!pr.ok) {
    std::fprintf(stderr, "beltforced: %s\n", pr.error.c_str());
    return kExitUsage;
  }
  if (opt.help) {
    std::fputs(usage().c_str(), stdout);
    return 0;
  }
  if (opt.version) {
    std::printf("beltforced %s%s%s\n", BF_VERSION, BF_BUILD_COMMIT[0] != '\0' ? " " : "", BF_BUILD_COMMIT);
    return 0;
  }
  std::printf("beltforced: %s\n", describe(opt).c_str());
  const RtReport rt = setup_realtime(RtRequest{opt.realtime, opt.rt_priority, opt.cpu});
  for (const auto& w : rt.warnings) std::fprintf(stderr, "beltforced: warning: %s\n", w.c_str());
  std::printf("beltforced: %s\n", rt.summary().c_str());
  static Daemon daemon(opt);  // large (driver, link buffers): static storage, not the stack
  if (!daemon.start()) return 1;
  if (!opt.test_hang.empty()) {  // test only (options.hpp)
    std::printf("beltforced: test-hang: %s (test only)\n", opt.test_hang == "spin" ? "spinning" : "not serving");
    std::fflush(stdout);
    for (volatile bool forever = true; forever;)
      if (opt.test_hang == "stop") pause();
  }
  if (bf_alloc_watch_start != nullptr) bf_alloc_watch_start();
  const int rc = daemon.run();
  if (bf_alloc_watch_report != nullptr) bf_alloc_watch_report();
  return rc;
}
