#include "firmware/rsi/rsi_number.hpp"

#include <cstdint>
#include <cstdio>
#include <span>
#include <string_view>

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::rsi;
using fx::q16;

namespace {

std::int32_t parsed_raw(std::string_view s) {
  q16 v = q16::from_raw(123456789);
  const NumberError e = parse_q16(s, v);
  CHECK_EQUAL(static_cast<int>(NumberError::Ok), static_cast<int>(e));
  return v.raw();
}

NumberError parse_error(std::string_view s) {
  q16 v;
  return parse_q16(s, v);
}

// Independent reference: integer-part + fraction digits as a ratio (fixed.hpp's div_round).
std::int32_t reference_raw(bool neg, std::int64_t num, std::int64_t den) {
  return q16::ratio(neg ? -num : num, den).raw();
}

// Tiny deterministic generator (no <random> on the target).
struct Lcg {
  std::uint64_t s = 0x9E3779B97F4A7C15ULL;
  std::uint32_t next() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<std::uint32_t>(s >> 33);
  }
};

// NUL-terminated text of v (buf holds 16).
const char* fmt(q16 v, char (&buf)[16]) {
  const std::size_t n = format_q16_4dp(v, std::span<char>(buf, 15));
  buf[n] = '\0';
  return buf;
}

}  // namespace

TEST_GROUP(RsiNumber){};

TEST(RsiNumber, PlainDecimals) {
  CHECK_EQUAL(0, parsed_raw("0"));
  CHECK_EQUAL(0, parsed_raw("0.00000"));
  CHECK_EQUAL(0, parsed_raw("-0.0"));
  CHECK_EQUAL(65536, parsed_raw("1"));
  CHECK_EQUAL(65536 * 6 + 26214, parsed_raw("6.4"));  // 0.4 * 65536 = 26214.4 -> 26214
  CHECK_EQUAL(-(65536 * 6 + 26214), parsed_raw("-6.4"));
  CHECK_EQUAL(32768, parsed_raw(".5"));
  CHECK_EQUAL(65536 * 6, parsed_raw("6."));
  CHECK_EQUAL(65536 * 12, parsed_raw("+12"));
  CHECK_EQUAL(65536 * 7, parsed_raw("0007.000"));
  CHECK_EQUAL(reference_raw(false, 50001234, 100000), parsed_raw("500.01234"));
}

TEST(RsiNumber, RoundsToNearestTiesAwayFromZero) {
  // Half an LSB is 2^-17 = 0.00000762939453125 exactly.
  CHECK_EQUAL(1, parsed_raw("0.00000762939453125"));
  CHECK_EQUAL(-1, parsed_raw("-0.00000762939453125"));
  CHECK_EQUAL(0, parsed_raw("0.00000762939453124"));
  CHECK_EQUAL(0, parsed_raw("0.0000076293945312499999"));  // past 17 digits: still below the tie
  CHECK_EQUAL(1, parsed_raw("0.0000076293945312500001"));
  CHECK_EQUAL(3, parsed_raw("0.0000381469726562500"));  // 2.5 LSB -> 3
  CHECK_EQUAL(-3, parsed_raw("-0.00003814697265625"));
  // Rounding carries into the integer part.
  CHECK_EQUAL(65536, parsed_raw("0.99999999"));
  CHECK_EQUAL(-65536 * 3, parsed_raw("-2.999999999"));
}

TEST(RsiNumber, RangeEdges) {
  CHECK_EQUAL(INT32_MAX, parsed_raw("32767.99998474121"));  // (2^31 - 1) / 2^16 rounded to decimals
  CHECK_EQUAL(INT32_MIN, parsed_raw("-32768"));
  CHECK_EQUAL(INT32_MIN, parsed_raw("-32768.0000076"));      // rounds to exactly -2^31
  CHECK_EQUAL(static_cast<int>(NumberError::OutOfRange), static_cast<int>(parse_error("32768")));
  CHECK_EQUAL(static_cast<int>(NumberError::OutOfRange), static_cast<int>(parse_error("32767.99999237060546875")));  // rounds up to 2^31
  CHECK_EQUAL(static_cast<int>(NumberError::OutOfRange), static_cast<int>(parse_error("-32768.0000077")));
  CHECK_EQUAL(static_cast<int>(NumberError::OutOfRange), static_cast<int>(parse_error("99999999999999999999")));
}

TEST(RsiNumber, RefusesWhatIsNotAFixedPointDecimal) {
  const char* bad[] = {"", "-", "+", ".", "-.", "1.2.3", "1,5", " 1", "1 ", "0x10", "inf", "nan", "--1", "+-1", "1-", "abc", "1/2"};
  for (const char* s : bad) {
    const NumberError e = parse_error(s);
    if (e != NumberError::NotANumber) FAIL(s);
  }
  CHECK_EQUAL(static_cast<int>(NumberError::Exponent), static_cast<int>(parse_error("1e3")));
  CHECK_EQUAL(static_cast<int>(NumberError::Exponent), static_cast<int>(parse_error("1.5E-2")));
  CHECK_EQUAL(static_cast<int>(NumberError::TooLong), static_cast<int>(parse_error("0.000000000000000000000000000000001")));
  std::uint32_t u = 0;
  CHECK_EQUAL(static_cast<int>(NumberError::Ok), static_cast<int>(parse_uint("42", 100, u)));
  CHECK_EQUAL(42U, u);
  CHECK_EQUAL(static_cast<int>(NumberError::OutOfRange), static_cast<int>(parse_uint("101", 100, u)));
  CHECK_EQUAL(static_cast<int>(NumberError::NotANumber), static_cast<int>(parse_uint("-1", 100, u)));
  CHECK_EQUAL(static_cast<int>(NumberError::NotANumber), static_cast<int>(parse_uint("", 100, u)));
  CHECK_EQUAL(static_cast<int>(NumberError::Exponent), static_cast<int>(parse_uint("1e2", 100, u)));
}

TEST(RsiNumber, RandomDecimalsMatchTheRatioReference) {
  Lcg g;
  char buf[40];
  for (int k = 0; k < 20000; ++k) {
    const std::uint32_t ip = g.next() % 32768U;
    const int nd = static_cast<int>(g.next() % 10U);  // 0..9 fraction digits
    std::int64_t den = 1;
    for (int d = 0; d < nd; ++d) den *= 10;
    const std::int64_t frac = nd == 0 ? 0 : static_cast<std::int64_t>(g.next()) % den;
    const bool neg = (g.next() & 1U) != 0;
    int n = std::snprintf(buf, sizeof buf, "%s%u", neg ? "-" : "", static_cast<unsigned>(ip));
    if (nd > 0) n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), ".%0*lld", nd, static_cast<long long>(frac));
    const std::int32_t want = reference_raw(neg, static_cast<std::int64_t>(ip) * den + frac, den);
    const std::int32_t got = parsed_raw(std::string_view(buf, static_cast<std::size_t>(n)));
    if (want != got) FAIL(buf);
  }
}

TEST(RsiNumber, FormatsFourDecimalsRoundedNeverMinusZero) {
  char b[16];
  STRCMP_EQUAL("0.0000", (fmt(q16::zero(), b)));
  STRCMP_EQUAL("1.0000", (fmt(q16::one(), b)));
  STRCMP_EQUAL("-6.4000", (fmt(q16::ratio(-64, 10), b)));
  STRCMP_EQUAL("0.0000", (fmt(q16::from_raw(-1), b)));   // -0.0000153 -> "0.0000"
  STRCMP_EQUAL("0.0000", (fmt(q16::from_raw(-3), b)));   // -0.0000458
  STRCMP_EQUAL("-0.0001", (fmt(q16::from_raw(-4), b)));  // -0.0000610
  STRCMP_EQUAL("0.0001", (fmt(q16::from_raw(4), b)));
  // Exactly half of 0.0001: 0.00005 = 3.2768 raw is never a tie on raw values; 1.99995 -> 2.0000.
  STRCMP_EQUAL("2.0000", (fmt(q16::ratio(199995, 100000), b)));
  STRCMP_EQUAL("32768.0000", (fmt(q16::max(), b)));
  STRCMP_EQUAL("-32768.0000", (fmt(q16::min(), b)));
  char small[5];
  CHECK_EQUAL(0U, format_q16_4dp(q16::one(), small));  // "1.0000" needs 6
}

TEST(RsiNumber, FormatThenParseIsWithinHalfAFourDecimalStep) {
  // 1e-4 / 2 = 3.2768 LSB: parsing the printed text lands within 4 LSB of where it started.
  char b[16];
  for (std::int64_t raw = INT32_MIN; raw <= INT32_MAX; raw += 9973 * 7) {
    const q16 v = q16::from_raw(static_cast<std::int32_t>(raw));
    const std::int32_t back = parsed_raw(fmt(v, b));
    const std::int64_t d = static_cast<std::int64_t>(back) - raw;
    if (d > 4 || d < -4) FAIL("round trip");
  }
}

// from_wire_units is the 32-bit form of q16::ratio(u, 1e4): equal on a stride over all of int32,
// around the saturation edges (+-32768 mm = +-327680000 units) and on every unit near zero.
TEST(RsiNumber, FromWireUnitsEqualsExactRatio) {
  const auto same = [](std::int32_t u) { return from_wire_units(u) == q16::ratio(u, kWireScale); };
  for (std::int64_t u = INT32_MIN; u <= INT32_MAX; u += 21473) CHECK(same(static_cast<std::int32_t>(u)));
  for (std::int32_t d = -20000; d <= 20000; ++d) {
    CHECK(same(d));
    CHECK(same(327680000 + d));
    CHECK(same(-327680000 + d));
  }
  CHECK(same(INT32_MAX));
  CHECK(same(INT32_MIN));
  CHECK_EQUAL(INT32_MAX, from_wire_units(327680000).raw());
  CHECK_EQUAL(INT32_MIN, from_wire_units(-327680000).raw());
  CHECK_EQUAL(INT32_MIN, from_wire_units(INT32_MIN).raw());
}

namespace {

// Writes [-]ip[.frac with nd digits] into buf (no printf: exact control of every digit).
std::size_t decimal_text(char* buf, bool neg, std::uint32_t ip, std::uint64_t frac, int nd) {
  char tmp[40];
  std::size_t n = 0;
  for (int d = 0; d < nd; ++d, frac /= 10U) tmp[n++] = static_cast<char>('0' + frac % 10U);
  if (nd > 0) tmp[n++] = '.';
  do {
    tmp[n++] = static_cast<char>('0' + ip % 10U);
    ip /= 10U;
  } while (ip != 0);
  if (neg) tmp[n++] = '-';
  for (std::size_t k = 0; k < n; ++k) buf[k] = tmp[n - 1 - k];
  buf[n] = '\0';  // FAIL() prints it
  return n;
}

// parse_q16 against q16::ratio(+-(ip * 10^nd + frac), 10^nd), the exact rounded quotient; values
// beyond q16 must be OutOfRange where ratio saturates. nd <= 9 keeps 2 * num * 2^16 in int64.
void expect_ratio(bool neg, std::uint32_t ip, std::uint64_t frac, int nd) {
  char buf[40];
  const std::size_t n = decimal_text(buf, neg, ip, frac, nd);
  std::int64_t den = 1;
  for (int d = 0; d < nd; ++d) den *= 10;
  const std::int64_t num = static_cast<std::int64_t>(ip) * den + static_cast<std::int64_t>(frac);
  // In range iff the exact value rounds inside [-2^31, 2^31 - 1] raw: compare 2*num*2^16 with
  // (2*limit + 1)*den, rounding ties away from zero (away = out for the positive edge).
  const std::int64_t twice = 2 * num * 65536;
  const bool in_range = neg ? twice < (2 * 2147483648LL + 1) * den : twice < (2 * 2147483647LL + 1) * den;
  q16 got = q16::from_raw(123456789);
  const NumberError e = parse_q16(std::string_view(buf, n), got);
  if (!in_range) {
    if (e != NumberError::OutOfRange) FAIL(buf);
    return;
  }
  if (e != NumberError::Ok || got.raw() != q16::ratio(neg ? -num : num, den).raw()) FAIL(buf);
}

}  // namespace

// The 32-bit fast path (<= 6 fraction digits) and the 64-bit one (7..17) against the exact ratio:
// every 0..4-digit fraction of a few integer parts (both signs), the decimals on either side of
// every 7th half-LSB point in 5 and 6 digits, random 7..9-digit fractions, the range edges,
// negative zero, the longest accepted text and exact ties (which need 17 digits: 2^-17 = 5^17/10^17).
TEST(RsiNumber, DenseDecimalsEqualTheExactRatio) {
  for (std::uint32_t ip : {0U, 1U, 445U, 32767U}) {
    for (int nd = 0; nd <= 4; ++nd) {
      std::uint64_t den = 1;
      for (int d = 0; d < nd; ++d) den *= 10;
      for (std::uint64_t f = 0; f < den; ++f) {
        expect_ratio(false, ip, f, nd);
        expect_ratio(true, ip, f, nd);
      }
    }
  }
  // Around every half-LSB point in 5 and 6 digits: f / 10^nd closest to (2k + 1) / 2^17.
  for (int nd = 5; nd <= 6; ++nd) {
    std::uint64_t den = 1;
    for (int d = 0; d < nd; ++d) den *= 10;
    for (std::uint64_t k = 0; k < 65536; k += 7) {
      const std::uint64_t f = ((2 * k + 1) * den) >> 17;
      for (std::uint64_t g = f == 0 ? 0 : f - 1; g <= f + 1 && g < den; ++g) {
        expect_ratio(false, 12U, g, nd);
        expect_ratio(true, 32767U, g, nd);
      }
    }
  }
  // 7..9 digits (the 64-bit path; longer ones are checked against the old code in
  // tests/host/rsi_parser_diff_test.cpp): random fractions.
  Lcg r;
  for (int nd = 7; nd <= 9; ++nd) {
    std::uint64_t den = 1;
    for (int d = 0; d < nd; ++d) den *= 10;
    for (int k = 0; k < 5000; ++k) {
      const std::uint64_t f = ((static_cast<std::uint64_t>(r.next()) << 20) ^ r.next()) % den;
      expect_ratio((k & 1) != 0, r.next() % 32769U, f, nd);
    }
  }
  // Edges: +-32767.x, -32768.x, negative zero in every length, the longest accepted text.
  for (int nd = 0; nd <= 6; ++nd) {
    std::uint64_t den = 1;
    for (int d = 0; d < nd; ++d) den *= 10;
    for (std::uint64_t f : {std::uint64_t{0}, std::uint64_t{1}, den / 2, den - 1}) {
      if (f >= den && nd > 0) continue;
      expect_ratio(false, 32767U, nd == 0 ? 0 : f, nd);
      expect_ratio(true, 32767U, nd == 0 ? 0 : f, nd);
      expect_ratio(true, 32768U, nd == 0 ? 0 : f, nd);
      expect_ratio(false, 32768U, nd == 0 ? 0 : f, nd);
      expect_ratio(true, 0U, 0, nd);
    }
  }
  // Over 9 integer digits (the 32-bit accumulator could wrap: 2^32 would read as 0).
  CHECK_EQUAL(static_cast<int>(NumberError::OutOfRange), static_cast<int>(parse_error("4294967296")));
  CHECK_EQUAL(static_cast<int>(NumberError::OutOfRange), static_cast<int>(parse_error("-4294967296.5")));
  CHECK_EQUAL(98304, parsed_raw("0000000000001.5"));
  CHECK_EQUAL(INT32_MIN, parsed_raw("-00000000000032768"));
  // Four fraction digits are read at once: bytes next to '0'..'9' must still be refused.
  CHECK_EQUAL(static_cast<int>(NumberError::NotANumber), static_cast<int>(parse_error("1.123:")));
  CHECK_EQUAL(static_cast<int>(NumberError::NotANumber), static_cast<int>(parse_error("1.12/4")));
  CHECK_EQUAL(static_cast<int>(NumberError::NotANumber), static_cast<int>(parse_error("1.\xFA""123")));
  CHECK_EQUAL(static_cast<int>(NumberError::NotANumber), static_cast<int>(parse_error("1.9999\xFF")));
  CHECK_EQUAL(q16::ratio(19999, 10000).raw(), parsed_raw("1.9999"));
  CHECK_EQUAL(q16::ratio(-123456789, 100000000).raw(), parsed_raw("-1.23456789"));
  CHECK_EQUAL(0, parsed_raw("-0"));
  CHECK_EQUAL(0, parsed_raw("-0.000000"));
  CHECK_EQUAL(0, parsed_raw("-0.00000000000000000000000000000"));  // 32 characters: the limit
  CHECK_EQUAL(static_cast<int>(NumberError::TooLong), static_cast<int>(parse_error("-0.000000000000000000000000000000")));
  // Exact ties (k + 1/2) / 2^16 need 17 digits: each rounds away from zero, its neighbour below does not.
  CHECK_EQUAL(1, parsed_raw("0.00000762939453125"));
  CHECK_EQUAL(-1, parsed_raw("-0.00000762939453125"));
  CHECK_EQUAL(0, parsed_raw("0.00000762939453124"));
  CHECK_EQUAL(32768, parsed_raw("0.49999237060546875"));  // (32767 + 1/2) / 2^16 -> 32768
  CHECK_EQUAL(32767, parsed_raw("0.49999237060546874"));
  CHECK_EQUAL(INT32_MAX, parsed_raw("32767.9999847412109374"));  // just below the tie to 2^31
  CHECK_EQUAL(static_cast<int>(NumberError::OutOfRange), static_cast<int>(parse_error("32767.99999237060546875")));
}
