// Real-time set-up of the daemon's process, each step only when permitted; what could not be done
// is reported as a warning (a desk machine runs unprivileged), never silently skipped:
//   mlockall(MCL_CURRENT | MCL_FUTURE)  no page faults on the control path
//   pre-faulted stack                   touch kPrefaultStack bytes of stack once, after mlockall
//   SCHED_FIFO priority                 preempts everything but kernel threads above it
//   CPU affinity                        pin to an isolated core (isolcpus/nohz_full on the board)
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace bf::linuxrt {

inline constexpr std::size_t kPrefaultStack = 256 * 1024;

struct RtRequest {
  bool enabled = true;
  int fifo_priority = 80;  // 0: none
  int cpu = -1;            // -1: none
};

struct RtReport {
  bool memory_locked = false;
  bool stack_prefaulted = false;
  bool fifo = false;
  bool pinned = false;
  bool preempt_rt_kernel = false;  // /sys/kernel/realtime reads 1
  std::vector<std::string> warnings;
  std::string summary() const;
};

RtReport setup_realtime(const RtRequest& req);

}  // namespace bf::linuxrt
