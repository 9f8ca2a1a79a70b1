#include "firmware/rsi/rsi_number.hpp"

namespace bf::rsi {
namespace {

constexpr bool is_digit(char c) { return c >= '0' && c <= '9'; }
constexpr std::uint64_t kFive17 = 762939453125ULL;  // 5^17
constexpr int kFracDigits = 17;

}  // namespace

NumberError parse_q16(std::string_view s, fx::q16& out) {
  if (s.empty()) return NumberError::NotANumber;
  if (s.size() > kMaxNumberChars) return NumberError::TooLong;
  std::size_t i = 0;
  bool neg = false;
  if (s[0] == '+' || s[0] == '-') {
    neg = s[0] == '-';
    i = 1;
  }
  // Integer part: anything at or above 2^15 is out of range whatever follows; keep reading so a
  // malformed tail is still reported as malformed.
  std::uint32_t ip = 0;
  bool too_big = false;
  std::size_t digits = 0;
  for (; i < s.size() && is_digit(s[i]); ++i, ++digits) {
    if (!too_big) {
      ip = ip * 10U + static_cast<std::uint32_t>(s[i] - '0');
      if (ip > 32768U) too_big = true;
    }
  }
  std::uint64_t f17 = 0;  // first 17 fraction digits, zero-padded
  int fd = 0;
  if (i < s.size() && s[i] == '.') {
    for (++i; i < s.size() && is_digit(s[i]); ++i, ++digits) {
      if (fd < kFracDigits) {
        f17 = f17 * 10U + static_cast<std::uint64_t>(s[i] - '0');
        ++fd;
      }
    }
  }
  if (i < s.size()) return (s[i] == 'e' || s[i] == 'E') && digits > 0 ? NumberError::Exponent : NumberError::NotANumber;
  if (digits == 0) return NumberError::NotANumber;
  if (too_big) return NumberError::OutOfRange;
  for (; fd < kFracDigits; ++fd) f17 *= 10U;
  const std::uint64_t frac_raw = (f17 / kFive17 + 1U) >> 1;  // round(frac * 2^16), ties up in magnitude
  const std::uint64_t mag = (std::uint64_t{ip} << 16) + frac_raw;
  // q16 holds [-2^31, 2^31 - 1] raw: the negative side has one more value.
  if (mag > (neg ? 0x80000000ULL : 0x7FFFFFFFULL)) return NumberError::OutOfRange;
  const std::int64_t raw = neg ? -static_cast<std::int64_t>(mag) : static_cast<std::int64_t>(mag);
  out = fx::q16::from_raw(static_cast<std::int32_t>(raw));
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
