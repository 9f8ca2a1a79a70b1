#include "boards/linux-rt/rt_setup.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

namespace bf::linuxrt {

namespace {
// Touches every page of a stack-sized buffer so the pages are mapped (and, after mlockall, locked).
__attribute__((noinline)) void prefault_stack() {
  volatile unsigned char buf[kPrefaultStack];
  const long page = sysconf(_SC_PAGESIZE) > 0 ? sysconf(_SC_PAGESIZE) : 4096;
  for (std::size_t i = 0; i < sizeof buf; i += static_cast<std::size_t>(page)) buf[i] = 0;
}
}  // namespace

RtReport setup_realtime(const RtRequest& req) {
  RtReport r;
  std::ifstream rt("/sys/kernel/realtime");
  int flag = 0;
  r.preempt_rt_kernel = rt && (rt >> flag) && flag == 1;
  if (!req.enabled) {
    r.warnings.push_back("real-time set-up disabled (--no-realtime): latency is not bounded");
    return r;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.memory_locked = true;
  } else {
    r.warnings.push_back(std::string("mlockall: ") + std::strerror(errno) +
                         " (needs CAP_IPC_LOCK or LimitMEMLOCK=infinity): page faults may add latency");
  }
  prefault_stack();
  r.stack_prefaulted = true;
  if (req.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(req.cpu), &set);
    if (sched_setaffinity(0, sizeof set, &set) == 0) r.pinned = true;
    else r.warnings.push_back("sched_setaffinity(CPU " + std::to_string(req.cpu) + "): " + std::strerror(errno));
  }
  if (req.fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = req.fifo_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) r.fifo = true;
    else
      r.warnings.push_back("SCHED_FIFO " + std::to_string(req.fifo_priority) + ": " + std::strerror(errno) +
                           " (needs CAP_SYS_NICE or LimitRTPRIO): running at normal priority");
  }
  if (!r.preempt_rt_kernel) r.warnings.push_back("kernel is not PREEMPT_RT (/sys/kernel/realtime): expect millisecond outliers");
  return r;
}

std::string RtReport::summary() const {
  std::string s = "realtime: mlockall=";
  s += memory_locked ? "yes" : "no";
  s += " stack-prefaulted=";
  s += stack_prefaulted ? "yes" : "no";
  s += " SCHED_FIFO=";
  s += fifo ? "yes" : "no";
  s += " pinned=";
  s += pinned ? "yes" : "no";
  s += " PREEMPT_RT=";
  s += preempt_rt_kernel ? "yes" : "no";
  return s;
}

}  // namespace bf::linuxrt
