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

// Writes the 4-decimal text of v into out; returns the length, or 0 when out is too small.
std::size_t format_q16_4dp(fx::q16 v, std::span<char> out);

}  // namespace bf::rsi
