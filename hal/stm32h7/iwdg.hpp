// IWDG1 (independent watchdog, LSI 32 kHz) behind hal::Watchdog. Once started it cannot be
// stopped (RM0433 §45.3): only a reset ends it, which is the point.
#pragma once

#include <cstdint>

#include "hal/watchdog.hpp"

namespace bf::stm32h7 {

class Iwdg {
 public:
  // timeout 1..32768 ms (prescaler /4 .. /256 chosen to fit the 12-bit reload); false if outside.
  bool start(std::uint32_t timeout_ms);
  void kick();
  // Read once at boot (RCC_RSR.IWDG1RSTF), then the reset flags are cleared.
  bool caused_last_reset();

 private:
  bool checked_ = false, was_iwdg_ = false;
};

static_assert(hal::Watchdog<Iwdg>);

// The prescaler index (PR: 0 = /4 ... 6 = /256) and reload for timeout_ms; false when impossible.
constexpr bool iwdg_divider(std::uint32_t timeout_ms, std::uint32_t& pr, std::uint32_t& rlr) {
  if (timeout_ms == 0) return false;
  for (std::uint32_t p = 0; p <= 6; ++p) {
    const std::uint32_t div = 4u << p;
    const std::uint64_t ticks = (std::uint64_t{32000} * timeout_ms / 1000 + div - 1) / div;  // round up: never shorter
    if (ticks >= 1 && ticks <= 4096) {
      pr = p;
      rlr = static_cast<std::uint32_t>(ticks - 1);
      return true;
    }
  }
  return false;
}

}  // namespace bf::stm32h7
