// Monotonic clock contract: nanoseconds since an arbitrary start, never going backwards.
// hal/virtual advances only when told (deterministic tests); hal/linux reads CLOCK_MONOTONIC;
// the MCU counts SysTick/timer ticks.
#pragma once

#include <concepts>
#include <cstdint>

namespace bf::hal {

template <class T>
concept Clock = requires(const T& c) {
  { c.now_ns() } -> std::same_as<std::uint64_t>;
};

}  // namespace bf::hal
