// The emulated board's watchdog: a stand-in. mps2-an500 has a CMSDK watchdog, but under TCG on a
// shared host the guest stalls now and then for tens of ms (docs/emulated-mcu.md), which a real
// 50 ms timeout would turn into resets that say nothing about the firmware. So this one only
// measures what the NUCLEO's IWDG would judge: the longest gap between two kicks, and how many
// gaps exceeded the timeout (printed in the image's status line). It never resets; it never
// reports a watchdog reset (caused_last_reset() false: QEMU starts cold every time).
#pragma once

#include <cstdint>

#include "boards/qemu-mps2-an500/board_time.hpp"
#include "hal/watchdog.hpp"

namespace bf::mps2 {

class StandInWatchdog {
 public:
  bool start(std::uint32_t timeout_ms) {
    if (timeout_ms == 0) return false;
    timeout_ns_ = std::uint64_t{timeout_ms} * 1'000'000u;
    last_ = now_ns();
    return true;
  }
  void kick() {
    const std::uint64_t now = now_ns();
    const std::uint64_t gap = now - last_;
    if (gap > max_gap_ns_) max_gap_ns_ = gap;
    if (timeout_ns_ != 0 && gap > timeout_ns_) ++would_reset_;
    last_ = now;
  }
  bool caused_last_reset() const { return false; }

  std::uint64_t max_gap_ns() const { return max_gap_ns_; }
  std::uint32_t would_reset() const { return would_reset_; }  // gaps longer than the timeout

 private:
  std::uint64_t timeout_ns_ = 0, last_ = 0, max_gap_ns_ = 0;
  std::uint32_t would_reset_ = 0;
};
static_assert(hal::Watchdog<StandInWatchdog>);

}  // namespace bf::mps2
