// Watchdog on a VirtualClock: expires when not kicked within the timeout. The test decides when
// the "hardware" resets (reset_if_expired()), after which caused_last_reset() reports true, as
// the MCU's reset-cause register would on the next boot.
#pragma once

#include <cstdint>

#include "hal/virtual/virtual_clock.hpp"
#include "hal/watchdog.hpp"

namespace bf::hal {

class VirtualWatchdog {
 public:
  explicit VirtualWatchdog(const VirtualClock& clock, bool reset_by_watchdog = false)
      : clock_(&clock), reset_cause_(reset_by_watchdog) {}

  bool start(std::uint32_t timeout_ms) {
    if (timeout_ms == 0) return false;
    timeout_ns_ = std::uint64_t{timeout_ms} * 1'000'000u;
    last_kick_ns_ = clock_->now_ns();
    running_ = true;
    return true;
  }
  void kick() {
    last_kick_ns_ = clock_->now_ns();
    ++kicks_;
  }
  bool caused_last_reset() const { return reset_cause_; }

  // Test side.
  bool running() const { return running_; }
  bool expired() const { return running_ && clock_->now_ns() - last_kick_ns_ > timeout_ns_; }
  // Models the reset: when expired, stops (a reset clears the watchdog until start()) and
  // records the reset cause. Returns whether it fired.
  bool reset_if_expired() {
    if (!expired()) return false;
    running_ = false;
    reset_cause_ = true;
    return true;
  }
  std::uint32_t kicks() const { return kicks_; }

 private:
  const VirtualClock* clock_;
  std::uint64_t timeout_ns_ = 0, last_kick_ns_ = 0;
  std::uint32_t kicks_ = 0;
  bool running_ = false, reset_cause_;
};
static_assert(Watchdog<VirtualWatchdog>);

}  // namespace bf::hal
