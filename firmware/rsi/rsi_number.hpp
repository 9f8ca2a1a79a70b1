// Exact text <-> Q15.16 conversion for RSI's fixed-point decimals ("0.00000", "-6.4").
//
// parse_q16: [+-]digits[.digits] (at least one digit; ".5" and "6." accepted) -> q16 rounded to
//   nearest, ties away from zero, by integer arithmetic only: with the fraction padded to 17
//   digits F17, frac * 2^17 = F17 / 5^17 exactly, so floor(frac * 2^17) is one uint64 division
//   and the rounded Q16 fraction is (that + 1) >> 1. Digits past the 17th cannot change that
//   floor (they add less than one unit of F17), so they are read and ignored. Exponents ("1e3"),
//   "inf"/"nan", hex, whitespace and empty strings are refused; values outside q16 are OutOfRange.
// format_q16_4dp: q16 -> "[-]int.dddd", rounded to nearest (ties away), never "-0.0000", no
//   exponent; at most 11 characters ("-32768.0000").
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/fixed/fixed.hpp"

namespace bf::rsi {

enum class NumberError : std::uint8_t { Ok = 0, NotANumber, Exponent, TooLong, OutOfRange };

// Longest number text accepted (sign, digits, point); RSI writes at most ~12.
inline constexpr std::size_t kMaxNumberChars = 32;
// Longest text format_q16_4dp writes.
inline constexpr std::size_t kMaxFormattedQ16 = 11;

NumberError parse_q16(std::string_view s, fx::q16& out);

// Unsigned decimal integer (digits only, no sign), at most `max`.
NumberError parse_uint(std::string_view s, std::uint32_t max, std::uint32_t& out);

// The wire's resolution: 4 decimals, so the robot sees multiples of 1e-4 (mm or deg).
inline constexpr std::int32_t kWireScale = 10000;
// v in units of 1e-4, rounded to nearest (ties away from zero) exactly as format_q16_4dp prints it.
constexpr std::int32_t to_wire_units(fx::q16 v) {
  const std::int64_t raw = v.raw();
  const std::uint64_t mag = raw < 0 ? static_cast<std::uint64_t>(-raw) : static_cast<std::uint64_t>(raw);
  const auto u = static_cast<std::int32_t>((mag * static_cast<std::uint64_t>(kWireScale) + 32768U) >> 16);
  return raw < 0 ? -u : u;
}
// The q16 nearest to u * 1e-4; to_wire_units(from_wire_units(u)) == u for every |u| <= 327679999,
// because a q16 step (1.5e-5) is finer than half a wire step (5e-5).
// Equal to q16::ratio(u, kWireScale) for every u (rounded to nearest, ties away from zero,
// saturating), in 32-bit arithmetic: u = whole * 1e4 + rest splits u * 2^16 / 1e4 into whole * 2^16
// and rest * 2^16 / 1e4 (< 2^30: exact in uint32). The limiter converts 12 values per cycle and a
// 64-bit division is a ~100-instruction library call on the Cortex-M7 (docs/mcu.md).
constexpr fx::q16 from_wire_units(std::int32_t u) {
  if (u == 0) return fx::q16::zero();  // the rotational axes of a correction, every cycle
  const std::uint32_t mag = u < 0 ? 0u - static_cast<std::uint32_t>(u) : static_cast<std::uint32_t>(u);
  const std::uint32_t whole = mag / static_cast<std::uint32_t>(kWireScale);
  const std::uint32_t rest = mag % static_cast<std::uint32_t>(kWireScale);
  if (whole >= 32768u) return u < 0 ? fx::q16::min() : fx::q16::max();
  const std::uint32_t raw = (whole << 16) + (rest * 65536u + 5000u) / 10000u;  // <= 2^31
  if (u < 0) return fx::q16::from_raw(static_cast<std::int32_t>(0u - raw));  // 2^31 -> INT32_MIN
  return raw > 0x7FFFFFFFu ? fx::q16::max() : fx::q16::from_raw(static_cast<std::int32_t>(raw));
}

// Writes the 4-decimal text of v into out; returns the length, or 0 when out is too small.
std::size_t format_q16_4dp(fx::q16 v, std::span<char> out);

}  // namespace bf::rsi
