// Monotonic time base from SysTick (hal::Clock): a 1 kHz interrupt counts milliseconds, the
// current count-down value gives the fraction, so now_ns() resolves one CPU cycle (2.08 ns at
// 480 MHz) and is monotonic across the tick boundary (the count is re-read around the fraction).
// Call now_ns() with interrupts enabled: with them masked a pending tick would not be counted.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace bf::stm32h7 {

class SysTickClock {
 public:
  // core_hz: the CPU clock (SysTick runs from it, CLKSOURCE = processor clock).
  static void start(std::uint32_t core_hz);
  std::uint64_t now_ns() const;
  static void on_tick();  // from SysTick_Handler

 private:
  static inline volatile std::uint64_t ms_ = 0;  // 64 bit: no wrap (32 bit would wrap after 49.7 days)
  static inline std::uint32_t reload_ = 0, core_hz_ = 1;
};

static_assert(hal::Clock<SysTickClock>);

}  // namespace bf::stm32h7
