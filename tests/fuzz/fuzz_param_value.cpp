// libFuzzer: the `beltforce param` value parser (host-tools/lib/params/param_text: parse_value
// and format_value, what `param set`, `param get` and scenario writes use), text typed by a user
// or read from a file.
//
// Input: byte 0 picks the parameter-table entry (modulo the number of entries, strings skipped),
// the rest is the value text, any bytes.
// Invariants (a break is a crash): parse_value either refuses with std::invalid_argument and a
// message, or returns a value that
//   * fits the entry's type on the wire (the SDO download carries wire_size bytes: a value that
//     does not fit would arrive as another value);
//   * round-trips through its printed form: parse(format(v)) == v, format(parse(format(v))) == format(v);
//   * is the number written: a plain decimal gives exactly that integer, or for Q15.16 the raw
//     value nearest to it (within half a step of 2^-16).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "host-tools/lib/params/param_text.hpp"

namespace {

using namespace bf::params;
using namespace bf::params::host;

bool fits(PType t, std::int64_t v) {
  switch (t) {
    case PType::Bool: return v == 0 || v == 1;
    case PType::U8: return v >= 0 && v <= 0xFF;
    case PType::I8: return v >= -128 && v <= 127;
    case PType::U16: return v >= 0 && v <= 0xFFFF;
    case PType::U32: return v >= 0 && v <= 0xFFFFFFFFll;
    case PType::I32:
    case PType::Q16: return v >= INT32_MIN && v <= INT32_MAX;
    default: return true;
  }
}

// A plain decimal ([+-]digits[.digits], at most 18 fraction digits and 30 integer digits) as
// num / 10^frac; false for anything else.
bool plain_decimal(const std::string& s, __int128& num, int& frac) {
  std::size_t i = 0;
  bool neg = false;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) neg = s[i++] == '-';
  num = 0;
  frac = 0;
  int digits = 0, int_digits = 0;
  bool dot = false;
  for (; i < s.size(); ++i) {
    if (s[i] == '.' && !dot) {
      dot = true;
      continue;
    }
    if (s[i] < '0' || s[i] > '9') return false;
    num = num * 10 + (s[i] - '0');
    ++digits;
    if (dot) ++frac;
    else ++int_digits;
    if (frac > 18 || int_digits > 30) return false;
  }
  if (digits == 0) return false;
  if (neg) num = -num;
  return true;
}

std::int64_t parse_or_refuse(const Entry& e, const std::string& text, bool& ok) {
  ok = false;
  try {
    const std::int64_t v = parse_value(e, text);
    ok = true;
    return v;
  } catch (const std::invalid_argument& ex) {
    if (ex.what() == nullptr || ex.what()[0] == '\0') __builtin_trap();  // a refusal says why
    return 0;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const std::vector<Entry>& all = entries();
  const Entry& e = all[data[0] % all.size()];
  const PType t = entry_type(e);
  if (t == PType::Str) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  bool ok = false;
  const std::int64_t v = parse_or_refuse(e, text, ok);
  if (!ok) return 0;
  if (!fits(t, v)) __builtin_trap();
  const std::string printed = format_value(e, v);
  bool ok2 = false;
  const std::int64_t back = parse_or_refuse(e, printed, ok2);
  if (!ok2 || back != v) __builtin_trap();
  if (format_value(e, back) != printed) __builtin_trap();
  __int128 num = 0;
  int frac = 0;
  if (plain_decimal(text, num, frac)) {
    __int128 den = 1;
    for (int k = 0; k < frac; ++k) den *= 10;
    if (t == PType::Q16) {
      // |v / 65536 - num / den| <= 2^-17  <=>  |2 (v den - num 65536)| <= den
      __int128 d = static_cast<__int128>(v) * den - num * 65536;
      if (d < 0) d = -d;
      if (2 * d > den) __builtin_trap();
    } else if (den != 1 || num != v) {
      __builtin_trap();  // a whole number is taken as written, a fraction refused
    }
  }
  return 0;
}
