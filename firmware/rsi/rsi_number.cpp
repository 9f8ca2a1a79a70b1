#include "firmware/rsi/rsi_number.hpp"

#include <array>

namespace bf::rsi {
namespace {

constexpr bool is_digit(char c) { return c >= '0' && c <= '9'; }
constexpr std::uint64_t kFive17 = 762939453125ULL;  // 5^17
// 10^k for k <= 17 - 7 (the 64-bit form's padding).
constexpr std::array<std::uint64_t, 11> kTenPow{1,         10,         100,         1000,       10000, 100000,
                                                1000000,   10000000,   100000000,   1000000000, 10000000000};

}  // namespace

std::uint32_t floor17_long(std::uint32_t fa, std::uint32_t fb, std::uint32_t nf) {
  // The fraction padded to 17 digits, F17 < 10^17: floor(F17 / 5^17) < 2^17.
  const std::uint64_t f17 = nf <= 9 ? std::uint64_t{fa} * kTenPow[17 - nf]
                                    : std::uint64_t{fa} * kTenPow[8] + std::uint64_t{fb} * kTenPow[17 - nf];
  return static_cast<std::uint32_t>(f17 / kFive17);
}

NumberError parse_q16(std::string_view s, fx::q16& out) {
  if (s.empty()) return NumberError::NotANumber;
  if (s.size() > kMaxNumberChars) return NumberError::TooLong;
  const char* const end = s.data() + s.size();
  DecimalScan d;
  const char* const p = scan_decimal(s.data(), end, d);
  if (p != end) return (*p == 'e' || *p == 'E') && d.digits > 0 ? NumberError::Exponent : NumberError::NotANumber;
  return finish_decimal(d, out);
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
