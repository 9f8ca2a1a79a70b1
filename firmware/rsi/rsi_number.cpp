#include "firmware/rsi/rsi_number.hpp"

#include <array>

namespace bf::rsi {
namespace {

constexpr bool is_digit(char c) { return c >= '0' && c <= '9'; }
// '0'..'9' -> 0..9; anything else -> above 9 (one compare per character instead of two).
constexpr std::uint32_t digit_of(char c) { return static_cast<std::uint32_t>(static_cast<unsigned char>(c)) - '0'; }
constexpr std::uint64_t kFive17 = 762939453125ULL;  // 5^17
constexpr int kFracDigits = 17;
// Fraction digits up to which the exact floor(frac * 2^17) needs only 32 bits (see parse_q16).
constexpr std::uint32_t kShortFrac = 6;
constexpr std::array<std::uint32_t, kShortFrac + 1> kFivePow{1, 5, 25, 125, 625, 3125, 15625};
// 10^k for k <= 17 - 7 (the 64-bit form's padding).
constexpr std::array<std::uint64_t, 11> kTenPow{1,         10,         100,         1000,       10000, 100000,
                                                1000000,   10000000,   100000000,   1000000000, 10000000000};

}  // namespace

// Cortex-M7 cost (docs/mcu.md): one pass over the text in 32-bit registers. With n fraction
// digits F (n <= 17 kept), frac * 2^17 = F * 10^(17-n) / 5^17 = F * 2^(17-n) / 5^n exactly, so for
// n <= 6 the floor is one 32-bit UDIV (F * 2^(17-n) < 5^6 * 2^17 < 2^32); RSI writes 4 or 5. Longer
// fractions take the 64-bit form (a library division). Both are the same rational: same result.
NumberError parse_q16(std::string_view s, fx::q16& out) {
  if (s.empty()) return NumberError::NotANumber;
  if (s.size() > kMaxNumberChars) return NumberError::TooLong;
  const char* p = s.data();
  const char* const end = p + s.size();
  bool neg = false;
  if (*p == '+' || *p == '-') {
    neg = *p == '-';
    ++p;
  }
  // Integer part: anything at or above 2^15 is out of range whatever follows; keep reading so a
  // malformed tail is still reported as malformed. ip stops growing once above 32768.
  const char* const int_from = p;
  std::uint32_t ip = 0;
  for (std::uint32_t d = 0; p != end && (d = digit_of(*p)) <= 9; ++p)
    if (ip <= 32768U) ip = ip * 10U + d;
  std::size_t digits = static_cast<std::size_t>(p - int_from);
  // Fraction: digits 1..9 in fa, 10..17 in fb (each fits 32 bits); later digits cannot change the
  // result (they add less than one unit of the 17-digit fraction) and are read and ignored.
  std::uint32_t fa = 0, fb = 0, nf = 0;
  if (p != end && *p == '.') {
    const char* const frac_from = ++p;
    for (std::uint32_t d = 0; p != end && (d = digit_of(*p)) <= 9; ++p) {
      if (nf < 9) fa = fa * 10U + d;
      else if (nf < static_cast<std::uint32_t>(kFracDigits)) fb = fb * 10U + d;
      if (nf < static_cast<std::uint32_t>(kFracDigits)) ++nf;
    }
    digits += static_cast<std::size_t>(p - frac_from);
  }
  if (p != end) return (*p == 'e' || *p == 'E') && digits > 0 ? NumberError::Exponent : NumberError::NotANumber;
  if (digits == 0) return NumberError::NotANumber;
  if (ip > 32767U + (neg ? 1U : 0U)) return NumberError::OutOfRange;
  std::uint32_t floor17 = 0;  // floor(frac * 2^17) <= 2^17 - 1
  if (nf <= kShortFrac) {
    floor17 = (fa << (static_cast<std::uint32_t>(kFracDigits) - nf)) / kFivePow[nf];
  } else {
    const std::uint64_t f17 = nf <= 9 ? std::uint64_t{fa} * kTenPow[17 - nf]
                                      : std::uint64_t{fa} * kTenPow[8] + std::uint64_t{fb} * kTenPow[17 - nf];
    floor17 = static_cast<std::uint32_t>(f17 / kFive17);
  }
  const std::uint32_t frac_raw = (floor17 + 1U) >> 1;  // round(frac * 2^16), ties up in magnitude
  const std::uint32_t mag = (ip << 16) + frac_raw;     // <= 2^31 + 2^16: no wrap
  // q16 holds [-2^31, 2^31 - 1] raw: the negative side has one more value.
  if (mag > (neg ? 0x80000000U : 0x7FFFFFFFU)) return NumberError::OutOfRange;
  out = fx::q16::from_raw(static_cast<std::int32_t>(neg ? 0U - mag : mag));
  return NumberError::Ok;
}

NumberError parse_uint(std::string_view s, std::uint32_t max, std::uint32_t& out) {
  if (s.empty()) return NumberError::NotANumber;
  if (s.size() > kMaxNumberChars) return NumberError::TooLong;
  std::uint64_t v = 0;
  bool too_big = false;
  for (char c : s) {
    if (!is_digit(c)) return (c == 'e' || c == 'E') ? NumberError::Exponent : NumberError::NotANumber;
    if (!too_big) {
      v = v * 10U + static_cast<std::uint64_t>(c - '0');
      if (v > max) too_big = true;
    }
  }
  if (too_big) return NumberError::OutOfRange;
  out = static_cast<std::uint32_t>(v);
  return NumberError::Ok;
}

std::size_t format_q16_4dp(fx::q16 v, std::span<char> out) {
  // v * 10^4 rounded to nearest, ties away from zero: |raw| * 10000 < 2^45, no overflow.
  const std::int32_t units = to_wire_units(v);
  const bool neg = units < 0;  // a negative value that rounds to zero prints "0.0000"
  // |units| <= 327680000 (to_wire_units of any q16): 32-bit divisions (a 64-bit one is a library
  // call on the Cortex-M7; the formatter runs six of these every RSI cycle).
  const std::uint32_t scaled = neg ? 0U - static_cast<std::uint32_t>(units) : static_cast<std::uint32_t>(units);
  char tmp[kMaxFormattedQ16];
  std::size_t n = 0;
  std::uint32_t ip = scaled / 10000U;
  std::uint32_t fp = scaled % 10000U;
  for (int d = 0; d < 4; ++d) {
    tmp[n++] = static_cast<char>('0' + fp % 10U);
    fp /= 10U;
  }
  tmp[n++] = '.';
  do {
    tmp[n++] = static_cast<char>('0' + ip % 10U);
    ip /= 10U;
  } while (ip != 0);
  if (neg) tmp[n++] = '-';
  if (out.size() < n) return 0;
  for (std::size_t k = 0; k < n; ++k) out[k] = tmp[n - 1 - k];
  return n;
}

}  // namespace bf::rsi
