// The event loop's periodic tick (sensor polling, CANopen timers, RSI gap check, watchdog kick),
// kept by deadline: the loop sleeps in epoll until the next tick is due or an event arrives, and
// runs the tick whenever its time has come, whatever else woke it.
//
// Why not a timerfd: on PREEMPT_RT a timerfd's hrtimer expires in softirq context, i.e. in the
// ktimers kthread at SCHED_FIFO 1, so any SCHED_FIFO load on the CPU (an emulator thread, another
// real-time task) delays beltforced's tick without bound; the epoll timeout of a SCHED_FIFO task
// is a hard hrtimer and is not delayed. And with a timerfd the tick ran only on its own event or
// on an idle 100 ms timeout, so a steady stream of CAN frames starved it: in a one-CPU PREEMPT_RT
// guest the daemon stopped kicking its watchdog and exited after 1 s (docs/linux-rt.md).
//
// Missed ticks are not replayed (the tick's work is idempotent per call: poll the sensor, run the
// node's timers); they are counted.
#pragma once

#include <cstdint>

namespace bf::linuxrt {

class TickSchedule {
 public:
  TickSchedule() = default;
  TickSchedule(std::uint64_t period_ns, std::uint64_t now_ns) : period_(period_ns ? period_ns : 1), next_(now_ns + period_) {}

  // Nanoseconds from `now` to the next tick; 0 when it is due.
  std::uint64_t wait_ns(std::uint64_t now) const { return now >= next_ ? 0 : next_ - now; }

  // True when a tick is due at `now`; the next deadline then moves to the first period boundary
  // after `now` (ticks skipped on the way are counted in missed()).
  bool due(std::uint64_t now) {
    if (now < next_) return false;
    const std::uint64_t behind = (now - next_) / period_;
    missed_ += behind;
    next_ += (behind + 1) * period_;
    ++ticks_;
    return true;
  }

  std::uint64_t ticks() const { return ticks_; }
  std::uint64_t missed() const { return missed_; }
  std::uint64_t period_ns() const { return period_; }

 private:
  std::uint64_t period_ = 1'000'000, next_ = 0, ticks_ = 0, missed_ = 0;
};

}  // namespace bf::linuxrt
