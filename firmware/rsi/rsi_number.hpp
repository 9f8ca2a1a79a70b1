// Exact text <-> Q15.16 conversion for RSI's fixed-point decimals ("0.00000", "-6.4").
//
// parse_q16: [+-]digits[.digits] (at least one digit; ".5" and "6." accepted) -> q16 rounded to
//   nearest, ties away from zero, by integer arithmetic only: with the fraction padded to 17
//   digits F17, frac * 2^17 = F17 / 5^17 exactly, and the rounded Q16 fraction is
//   (floor(frac * 2^17) + 1) >> 1; with n <= 6 fraction digits that floor is one 32-bit division
//   (F * 2^(17-n) / 5^n), beyond it one uint64 division. Digits past the 17th cannot change that
//   floor (they add less than one unit of F17), so they are read and ignored. Exponents ("1e3"),
//   "inf"/"nan", hex, whitespace and empty strings are refused; values outside q16 are OutOfRange.
// format_q16_4dp: q16 -> "[-]int.dddd", rounded to nearest (ties away), never "-0.0000", no
//   exponent; at most 11 characters ("-32768.0000").
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>
#include <type_traits>

#include "firmware/fixed/fixed.hpp"

namespace bf::rsi {

enum class NumberError : std::uint8_t { Ok = 0, NotANumber, Exponent, TooLong, OutOfRange };

// Longest number text accepted (sign, digits, point); RSI writes at most ~12.
inline constexpr std::size_t kMaxNumberChars = 32;
// Longest text format_q16_4dp writes.
inline constexpr std::size_t kMaxFormattedQ16 = 11;

NumberError parse_q16(std::string_view s, fx::q16& out);

// parse_q16 in two steps, so the RSI parser can convert a value while it looks for its closing
// quote (one pass over the text): scan_decimal reads the longest [+-]digits[.digits] prefix of
// [p, end) and returns where it stopped; finish_decimal converts what it read (when the text ended
// there) exactly as parse_q16 would, length check aside. Inline: on the Cortex-M7 a call and the
// scan's fields through memory cost more than the conversion (docs/mcu.md).
inline constexpr std::uint32_t kDecimalFracDigits = 17;
struct DecimalScan {
  bool neg = false;
  std::uint32_t ip = 0;      // integer part, exact up to 32768, above it only known to be above
  std::uint32_t fa = 0;      // fraction digits 1..9
  std::uint32_t fb = 0;      // fraction digits 10..17; later ones cannot change the result
  std::uint32_t nf = 0;      // fraction digits kept (<= 17)
  std::uint32_t digits = 0;  // all digits read, integer and fraction
};
[[gnu::always_inline]] constexpr const char* scan_decimal(const char* p, const char* end, DecimalScan& d) {
  // '0'..'9' -> 0..9, anything else above 9: one compare per character. Locals, not d's fields, in
  // the loops: the compiler keeps them in registers.
  const auto digit = [](char c) { return static_cast<std::uint32_t>(static_cast<unsigned char>(c)) - '0'; };
  bool neg = false;
  if (p != end && static_cast<unsigned char>(*p) < '0') {  // '+' and '-' sort below the digits
    neg = *p == '-';
    if (neg || *p == '+') ++p;
  }
  const char* const int_from = p;
  std::uint32_t ip = 0;
  for (std::uint32_t v = 0; p != end && (v = digit(*p)) <= 9; ++p) ip = ip * 10U + v;
  auto digits = static_cast<std::uint32_t>(p - int_from);
  if (digits > 9) {  // could have wrapped: again, growing only while <= 32768 (leading zeros count)
    ip = 0;
    for (const char* q = int_from; q != p; ++q)
      if (ip <= 32768U) ip = ip * 10U + digit(*q);
  }
  std::uint32_t fa = 0, fb = 0, nf = 0;
  if (p != end && *p == '.') {
    const char* const frac_from = ++p;
    // Digits 1..9 into fa (the common case ends here), 10..17 into fb, the rest only counted.
    const char* const end9 = end - p > 9 ? p + 9 : end;
    // RSI writes 4 decimals: four digits at once when the next four bytes are all digits (SWAR on
    // one 32-bit load; the bytes in memory order are the digits in reading order on little endian).
    if (!std::is_constant_evaluated() && std::endian::native == std::endian::little && end - p >= 4) {
      std::uint32_t x = 0;
      std::memcpy(&x, p, 4);
      // All four are '0'..'9' iff every high nibble is 3 and stays 3 after adding 6 (no byte > '9');
      // a carry between bytes needs a byte >= 0xFA, whose high nibble already fails.
      if (((x & 0xF0F0F0F0U) | (((x + 0x06060606U) & 0xF0F0F0F0U) >> 4)) == 0x33333333U) {
        x -= 0x30303030U;                     // bytes d0 d1 d2 d3, d0 the first digit
        x = x * 10U + (x >> 8);               // byte 0: d0 d1 as a number, byte 2: d2 d3
        fa = (x & 0xFFU) * 100U + ((x >> 16) & 0xFFU);
        p += 4;
      }
    }
    for (std::uint32_t v = 0; p != end9 && (v = digit(*p)) <= 9; ++p) fa = fa * 10U + v;
    nf = static_cast<std::uint32_t>(p - frac_from);
    if (nf == 9) {
      for (std::uint32_t v = 0; p != end && (v = digit(*p)) <= 9; ++p) {
        if (nf < kDecimalFracDigits) {
          fb = fb * 10U + v;
          ++nf;
        }
      }
    }
    digits += static_cast<std::uint32_t>(p - frac_from);
  }
  d = DecimalScan{neg, ip, fa, fb, nf, digits};
  return p;
}
// floor(frac * 2^17) for 7..17 fraction digits: one uint64 division (rsi_number.cpp).
std::uint32_t floor17_long(std::uint32_t fa, std::uint32_t fb, std::uint32_t nf);
// With n fraction digits F (n <= 17 kept), frac * 2^17 = F * 10^(17-n) / 5^17 = F * 2^(17-n) / 5^n
// exactly, so for n <= 6 the floor is one 32-bit UDIV (F * 2^(17-n) < 5^6 * 2^17 < 2^32); RSI writes
// 4 or 5. Longer fractions take the 64-bit form. Both are the same rational, so the same floor: the
// result does not depend on the path (rsi_number_test.cpp compares both with q16::ratio).
inline constexpr std::uint32_t kFivePow[7] = {1, 5, 25, 125, 625, 3125, 15625};
constexpr NumberError finish_decimal(const DecimalScan& d, fx::q16& out) {
  if (d.digits == 0) return NumberError::NotANumber;
  if (d.ip > 32767U + (d.neg ? 1U : 0U)) return NumberError::OutOfRange;
  const std::uint32_t floor17 =  // floor(frac * 2^17) <= 2^17 - 1
      d.nf <= 6 ? (d.fa << (kDecimalFracDigits - d.nf)) / kFivePow[d.nf] : floor17_long(d.fa, d.fb, d.nf);
  const std::uint32_t frac_raw = (floor17 + 1U) >> 1;  // round(frac * 2^16), ties up in magnitude
  const std::uint32_t mag = (d.ip << 16) + frac_raw;   // <= 2^31 + 2^16: no wrap
  // q16 holds [-2^31, 2^31 - 1] raw: the negative side has one more value.
  if (mag > (d.neg ? 0x80000000U : 0x7FFFFFFFU)) return NumberError::OutOfRange;
  out = fx::q16::from_raw(static_cast<std::int32_t>(d.neg ? 0U - mag : mag));
  return NumberError::Ok;
}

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
