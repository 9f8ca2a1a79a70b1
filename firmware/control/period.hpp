// The control period in seconds as Q0.32 (tc_us * 2^32 / 1e6), from the constant 2^48/1e6 so the
// per-cycle code multiplies instead of dividing (a 64-bit division costs ~80 instructions on the
// Cortex-M7). Relative error of the constant: 1e-9.
#pragma once

#include <cstdint>

namespace bf::control {

constexpr std::int64_t period_seconds_q32(std::uint32_t tc_us) {
  return (std::int64_t{tc_us} * 281474977 + (1 << 15)) >> 16;
}
// The same as an int32: for the periods valid() admits (tc_us <= 100000, 0.1 s = 429496730 < 2^31)
// the value fits, and a product with it is one SMULL instead of a 64 x 64 multiply.
constexpr std::int32_t period_seconds_q32_i32(std::uint32_t tc_us) {
  return static_cast<std::int32_t>(period_seconds_q32(tc_us > 100000u ? 100000u : tc_us));
}

}  // namespace bf::control
