// Edges of the saturating fixed-point core (fixed.hpp): every saturation, every rounding tie, division
// by zero, format changes, the accumulator, and a sweep of pseudo-random operands against double.
//
// Bound asserted by the sweeps: for results inside the range, |fixed - exact| <= 0.5 LSB (+1e-6 LSB
// for the double reference's own error: a double holds the exact product of two 32-bit raws
// to 2^-53 relative, i.e. < 2^-21 LSB at full scale). Portable: runs on the Cortex-M7 target too.
#include <cmath>
#include <cstdint>
#include <limits>

#include "firmware/fixed/fixed.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::fx;
using namespace bf::fx::literals;

namespace {

constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();
constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();

// xorshift64*: deterministic operands, identical on host and target.
struct Rng {
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  std::uint64_t next() {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return s * 2685821657736338717ull;
  }
  // Raw value with a random magnitude class, so small, medium and huge operands all occur.
  std::int32_t raw() {
    const std::uint64_t r = next();
    const int bits = static_cast<int>(r % 32u);  // 0..31 magnitude bits
    const std::uint32_t m = static_cast<std::uint32_t>(r >> 32) & ((bits == 31) ? 0x7FFFFFFFu : ((1u << bits) - 1u));
    const std::int32_t v = static_cast<std::int32_t>(m);
    return (r & (1ull << 31)) ? -v : v;
  }
};

// Error of a fixed-point result against an exact value, in LSB of format F.
template <int F>
double err_lsb(Fixed<F> got, double exact) {
  return std::fabs(static_cast<double>(got.raw()) - exact * static_cast<double>(Fixed<F>::one_raw));
}

constexpr double kHalfLsb = 0.5 + 1e-6;

}  // namespace

TEST_GROUP(Fixed){};

TEST(Fixed, ConstantsAndLiterals) {
  LONGS_EQUAL(65536, q16::one().raw());
  LONGS_EQUAL(1 << 30, q30::one().raw());
  LONGS_EQUAL(kMax, q16::max().raw());
  LONGS_EQUAL(kMin, q16::min().raw());
  LONGS_EQUAL(22938, (0.35_q16).raw());  // 0.35 * 65536 = 22937.6 -> 22938
  LONGS_EQUAL(-22938, q16::lit(-0.35).raw());
  LONGS_EQUAL(1, q16::lit(0.5 / 65536.0).raw());  // tie away from zero
  LONGS_EQUAL(-1, q16::lit(-0.5 / 65536.0).raw());
  LONGS_EQUAL(kMax, q16::lit(32767.99999).raw());  // 32767.99999 * 65536 rounds to 2^31 - 1
  LONGS_EQUAL(kMin, q16::lit(-32768.0).raw());
  LONGS_EQUAL(1 << 30, (1.0_q30).raw());
}

TEST(Fixed, FromIntSaturates) {
  LONGS_EQUAL(3 * 65536, q16::from_int(3).raw());
  LONGS_EQUAL(-3 * 65536, q16::from_int(-3).raw());
  LONGS_EQUAL(32767 * 65536, q16::from_int(32767).raw());
  LONGS_EQUAL(kMax, q16::from_int(32768).raw());
  LONGS_EQUAL(kMin, q16::from_int(-32768).raw());  // exactly representable
  LONGS_EQUAL(kMin, q16::from_int(-32769).raw());
  LONGS_EQUAL(kMax, q16::from_int(kMax).raw());
  LONGS_EQUAL(kMin, q16::from_int(kMin).raw());
  LONGS_EQUAL(kMax, q30::from_int(2).raw());
  LONGS_EQUAL(kMin, q30::from_int(-2).raw());
  LONGS_EQUAL(-(1 << 30), q30::from_int(-1).raw());
}

TEST(Fixed, AddSubSaturate) {
  const q16 lsb = q16::from_raw(1);
  LONGS_EQUAL(kMax, (q16::max() + lsb).raw());
  LONGS_EQUAL(kMax, (q16::max() + q16::max()).raw());
  LONGS_EQUAL(kMax - 1, (q16::max() - lsb).raw());
  LONGS_EQUAL(kMin, (q16::min() - lsb).raw());
  LONGS_EQUAL(kMin, (q16::min() + q16::min()).raw());
  LONGS_EQUAL(kMax, (q16::max() - q16::min()).raw());
  LONGS_EQUAL(kMin, (q16::min() - q16::max()).raw());
  LONGS_EQUAL(-1, (q16::min() + q16::max()).raw());
  q16 a = q16::max();
  a += lsb;
  LONGS_EQUAL(kMax, a.raw());
  a = q16::min();
  a -= lsb;
  LONGS_EQUAL(kMin, a.raw());
}

TEST(Fixed, NegSaturates) {
  LONGS_EQUAL(kMax, (-q16::min()).raw());  // -(-32768) does not fit: saturates, never wraps
  LONGS_EQUAL(-kMax, (-q16::max()).raw());
  LONGS_EQUAL(0, (-q16::zero()).raw());
  LONGS_EQUAL(kMax, abs(q16::min()).raw());
  LONGS_EQUAL(kMax, (-q30::min()).raw());
}

TEST(Fixed, MulSaturatesAndRoundsTiesAwayFromZero) {
  LONGS_EQUAL(kMax, (q16::from_int(200) * q16::from_int(200)).raw());
  LONGS_EQUAL(kMin, (q16::from_int(-200) * q16::from_int(200)).raw());
  LONGS_EQUAL(kMax, (q16::min() * q16::min()).raw());
  LONGS_EQUAL(kMin, (q16::min() * q16::one()).raw());
  LONGS_EQUAL(kMax, (q16::min() * -q16::one()).raw());
  LONGS_EQUAL(kMax, (q16::max() * q16::one()).raw());
  const q16 lsb = q16::from_raw(1), half = q16::lit(0.5);
  LONGS_EQUAL(1, (lsb * half).raw());    // 0.5 LSB -> 1
  LONGS_EQUAL(-1, (-lsb * half).raw());  // -0.5 LSB -> -1 (symmetric)
  LONGS_EQUAL(-1, (lsb * -half).raw());
  LONGS_EQUAL(0, (lsb * q16::from_raw(32767)).raw());  // 0.49998 LSB -> 0
  LONGS_EQUAL(0, (-lsb * q16::from_raw(32767)).raw());
  LONGS_EQUAL(2, (q16::from_raw(3) * half).raw());  // 1.5 -> 2
  LONGS_EQUAL(-2, (q16::from_raw(-3) * half).raw());
  // Integer scaling.
  LONGS_EQUAL(kMax, (q16::from_int(20000) * 2).raw());
  LONGS_EQUAL(kMin, (q16::from_int(20000) * -2).raw());
  LONGS_EQUAL(6 * 65536, (q16::from_int(3) * 2).raw());
  // *= saturates like *.
  q16 a = q16::from_int(1000);
  a *= q16::from_int(1000);
  LONGS_EQUAL(kMax, a.raw());
}

TEST(Fixed, MixedMulByQ30) {
  LONGS_EQUAL(q16::from_int(5).raw(), mul(q16::from_int(5), q30::one()).raw());
  LONGS_EQUAL(kMax, mul(q16::min(), q30::from_int(-1)).raw());
  LONGS_EQUAL(kMax, mul(q16::max(), q30::max()).raw());  // ~2 * max saturates
  LONGS_EQUAL(kMin, mul(q16::max(), q30::min()).raw());
  LONGS_EQUAL(1, mul(q16::from_raw(1), q30::lit(0.5)).raw());
  LONGS_EQUAL(-1, mul(q16::from_raw(-1), q30::lit(0.5)).raw());
  LONGS_EQUAL(0, mul(q16::from_raw(1), q30::from_raw((1 << 29) - 1)).raw());
}

TEST(Fixed, DivSaturatesRoundsAndHandlesZero) {
  LONGS_EQUAL(kMax, (q16::from_int(5) / q16::zero()).raw());
  LONGS_EQUAL(kMin, (q16::from_int(-5) / q16::zero()).raw());
  LONGS_EQUAL(0, (q16::zero() / q16::zero()).raw());
  LONGS_EQUAL(kMax, (q16::from_raw(1) / q16::zero()).raw());
  LONGS_EQUAL(kMax, (q16::from_int(1000) / q16::lit(0.001)).raw());
  LONGS_EQUAL(kMin, (q16::from_int(-1000) / q16::lit(0.001)).raw());
  LONGS_EQUAL(kMin, (q16::from_int(1000) / q16::lit(-0.001)).raw());
  LONGS_EQUAL(kMax, (q16::min() / -q16::one()).raw());  // 32768 does not fit
  LONGS_EQUAL(kMin, (q16::min() / q16::one()).raw());
  LONGS_EQUAL(kMax, (q16::max() / q16::from_raw(1)).raw());
  LONGS_EQUAL(kMin, (q16::min() / q16::from_raw(1)).raw());
  LONGS_EQUAL(kMax, (q16::min() / q16::from_raw(-1)).raw());
  const q16 two = q16::from_int(2);
  LONGS_EQUAL(1, (q16::from_raw(1) / two).raw());  // 0.5 LSB -> 1
  LONGS_EQUAL(-1, (q16::from_raw(-1) / two).raw());
  LONGS_EQUAL(-1, (q16::from_raw(1) / -two).raw());
  LONGS_EQUAL(1, (q16::from_raw(-1) / -two).raw());
  LONGS_EQUAL(2, (q16::from_raw(3) / two).raw());  // 1.5 -> 2
  LONGS_EQUAL(-2, (q16::from_raw(-3) / two).raw());
  LONGS_EQUAL(21845, (q16::one() / q16::from_int(3)).raw());   // 21845.33
  LONGS_EQUAL(43691, (two / q16::from_int(3)).raw());          // 43690.67
  LONGS_EQUAL(-43691, (-two / q16::from_int(3)).raw());
  LONGS_EQUAL(kMax, (q30::one() / q30::lit(0.25)).raw());      // 4 does not fit Q1.30
}

TEST(Fixed, RatioIsExactDecimalParsing) {
  LONGS_EQUAL((0.35_q16).raw(), q16::ratio(35, 100).raw());
  LONGS_EQUAL(q16::lit(-0.35).raw(), q16::ratio(-35, 100).raw());
  LONGS_EQUAL(q16::lit(-0.35).raw(), q16::ratio(35, -100).raw());
  LONGS_EQUAL((0.35_q16).raw(), q16::ratio(-35, -100).raw());
  LONGS_EQUAL(1, q16::ratio(1, 1 << 17).raw());  // exactly 0.5 LSB -> 1
  LONGS_EQUAL(-1, q16::ratio(-1, 1 << 17).raw());
  LONGS_EQUAL(0, q16::ratio(1, (1 << 17) + 1).raw());
  LONGS_EQUAL(kMax, q16::ratio(1, 0).raw());
  LONGS_EQUAL(kMin, q16::ratio(-1, 0).raw());
  LONGS_EQUAL(0, q16::ratio(0, 0).raw());
  LONGS_EQUAL(kMax, q16::ratio(32768, 1).raw());
  LONGS_EQUAL(kMin, q16::ratio(-32768, 1).raw());
  LONGS_EQUAL(kMin, q16::ratio(-32769, 1).raw());
  LONGS_EQUAL(kMax, q16::ratio(std::int64_t{1} << 50, 1).raw());
  LONGS_EQUAL(kMin, q16::ratio(std::int64_t{1} << 50, -1).raw());
  LONGS_EQUAL(kMin, q16::ratio(-(std::int64_t{1} << 50), 1).raw());
  LONGS_EQUAL(kMax, q16::ratio(std::numeric_limits<std::int64_t>::max(), 1).raw());
  LONGS_EQUAL(kMax, q16::ratio(std::numeric_limits<std::int64_t>::min(), -1).raw());
  // Many decimal digits: numerator and denominator both large, value small.
  LONGS_EQUAL(q16::one().raw(), q16::ratio(std::int64_t{1} << 50, std::int64_t{1} << 50).raw());
  LONGS_EQUAL((0.35_q16).raw(), q16::ratio(350000000000000000, 1000000000000000000).raw());
  LONGS_EQUAL(q30::lit(0.1234567891).raw(), q30::ratio(1234567891, 10000000000).raw());
  LONGS_EQUAL(q30::lit(-0.1234567891).raw(), q30::ratio(-1234567891, 10000000000).raw());
  LONGS_EQUAL(kMax, q30::ratio(20000000000, 10000000000).raw());
  LONGS_EQUAL(kMin, q30::ratio(-20000000000, 10000000000).raw());
  LONGS_EQUAL(q30::one().raw(), q30::ratio(std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::min()).raw());
  LONGS_EQUAL(-q30::one().raw(), q30::ratio(std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::min() + 1).raw());
}

TEST(Fixed, FormatChangeRoundsAndSaturates) {
  LONGS_EQUAL(q16::one().raw(), q30::one().to<16>().raw());
  LONGS_EQUAL(q30::one().raw(), q16::one().to<30>().raw());
  LONGS_EQUAL(kMax, q16::from_int(2).to<30>().raw());
  LONGS_EQUAL(kMin, q16::from_int(-3).to<30>().raw());
  LONGS_EQUAL(kMin, q16::from_int(-2).to<30>().raw());  // exactly -2: representable
  LONGS_EQUAL(1, q30::from_raw(1 << 13).to<16>().raw());  // tie: 0.5 LSB of Q16 -> 1
  LONGS_EQUAL(-1, q30::from_raw(-(1 << 13)).to<16>().raw());
  LONGS_EQUAL(0, q30::from_raw((1 << 13) - 1).to<16>().raw());
  LONGS_EQUAL(0, q30::from_raw(-((1 << 13) - 1)).to<16>().raw());
  LONGS_EQUAL(-(1 << 17), q30::min().to<16>().raw());  // -2 -> -2 exactly
  LONGS_EQUAL(1 << 17, q30::max().to<16>().raw());     // 1.9999999991 -> 2.0 (rounds up, fits Q16)
  // Round to int: ties away from zero.
  LONGS_EQUAL(3, q16::lit(2.5).round_to_int());
  LONGS_EQUAL(-3, q16::lit(-2.5).round_to_int());
  LONGS_EQUAL(2, q16::lit(2.49998).round_to_int());
  LONGS_EQUAL(-2, q16::lit(-2.49998).round_to_int());
  LONGS_EQUAL(32768, q16::max().round_to_int());
  LONGS_EQUAL(-32768, q16::min().round_to_int());
}

TEST(Fixed, FromDoubleRoundsSaturatesAndRejectsNaN) {
  LONGS_EQUAL(1, q16::from_double(0.5 / 65536).raw());
  LONGS_EQUAL(-1, q16::from_double(-0.5 / 65536).raw());
  LONGS_EQUAL(kMax, q16::from_double(1e9).raw());
  LONGS_EQUAL(kMin, q16::from_double(-1e9).raw());
  LONGS_EQUAL(kMax, q16::from_double(std::numeric_limits<double>::infinity()).raw());
  LONGS_EQUAL(kMin, q16::from_double(-std::numeric_limits<double>::infinity()).raw());
  LONGS_EQUAL(0, q16::from_double(std::numeric_limits<double>::quiet_NaN()).raw());
  DOUBLES_EQUAL(-32768.0, q16::min().to_double(), 0.0);
}

TEST(Fixed, HelpersClampMinMax) {
  const q16 lo = q16::from_int(-1), hi = q16::from_int(1);
  LONGS_EQUAL(hi.raw(), clamp(q16::max(), lo, hi).raw());
  LONGS_EQUAL(lo.raw(), clamp(q16::min(), lo, hi).raw());
  LONGS_EQUAL(0, clamp(q16::zero(), lo, hi).raw());
  LONGS_EQUAL(lo.raw(), min_of(lo, hi).raw());
  LONGS_EQUAL(hi.raw(), max_of(lo, hi).raw());
  CHECK(lo < hi);
  CHECK(q16::min() < q16::max());
}

TEST(Fixed, AccumulatorRoundsOnceAndSaturates) {
  // Ten products of 0.5 LSB each: per-term rounding would give 10 LSB, one rounding gives 5.
  Accumulator<16> acc;
  for (int i = 0; i < 10; ++i) acc.add(q16::from_raw(1), q16::lit(0.5));
  LONGS_EQUAL(5, acc.result().raw());
  Accumulator<16> neg;
  neg.add(q16::from_raw(-1), q16::lit(0.5));
  LONGS_EQUAL(-1, neg.result().raw());  // tie away from zero
  Accumulator<16, 30> rot;  // Q16 x Q30 -> Q16 (rotation rows)
  rot.add(q16::from_int(3), q30::lit(0.6));
  rot.add(q16::from_int(4), q30::lit(0.8));
  CHECK(err_lsb(rot.result(), 5.0) <= 1.0);  // 0.6, 0.8 are themselves rounded in Q30
  Accumulator<16> big;
  big.add(q16::from_int(30000), q16::from_int(30000));
  big.add(q16::from_int(30000), q16::from_int(30000));
  LONGS_EQUAL(kMax, big.result().raw());
  Accumulator<16> small;
  small.add(q16::from_int(-30000), q16::from_int(30000));
  LONGS_EQUAL(kMin, small.result().raw());
  LONGS_EQUAL(0, Accumulator<16>{}.result().raw());
  // Three full-scale Q16 x (+-1 in Q1.30) terms: the documented safe case, no int64 overflow.
  Accumulator<16, 30> rows;
  for (int k = 0; k < 3; ++k) rows.add(q16::min(), -q30::one());
  LONGS_EQUAL(kMax, rows.result().raw());
  Accumulator<16, 30> rows_neg;
  for (int k = 0; k < 3; ++k) rows_neg.add(q16::min(), q30::one());
  LONGS_EQUAL(kMin, rows_neg.result().raw());
}

// Random operands: in-range results within 0.5 LSB of the exact value; out-of-range results saturate.
TEST(Fixed, RandomAgainstDouble) {
  Rng rng;
  const double lo = static_cast<double>(kMin) / 65536.0, hi = static_cast<double>(kMax) / 65536.0;
  double max_err[5] = {0, 0, 0, 0, 0};  // add, sub, mul, div, q30 mul
  for (int n = 0; n < 20000; ++n) {
    const q16 a = q16::from_raw(rng.raw()), b = q16::from_raw(rng.raw());
    const double da = a.to_double(), db = b.to_double();
    const struct {
      q16 got;
      double exact;
    } cases[] = {{a + b, da + db}, {a - b, da - db}, {a * b, da * db}, {a / b, db == 0 ? 0.0 : da / db}};
    for (int k = 0; k < 4; ++k) {
      if (k == 3 && b.raw() == 0) continue;
      const double ex = cases[k].exact;
      if (ex > hi + 0.5 / 65536) {
        LONGS_EQUAL(kMax, cases[k].got.raw());
      } else if (ex < lo - 0.5 / 65536) {
        LONGS_EQUAL(kMin, cases[k].got.raw());
      } else {
        const double e = err_lsb(cases[k].got, ex);
        if (e > max_err[k]) max_err[k] = e;
        CHECK(e <= kHalfLsb);
      }
    }
    const q30 c = q30::from_raw(rng.raw());
    const double ex = da * c.to_double();
    if (ex > lo && ex < hi) {
      const double e = err_lsb(mul(a, c), ex);
      if (e > max_err[4]) max_err[4] = e;
      CHECK(e <= kHalfLsb);
    }
  }
  // Add and sub are exact in range.
  DOUBLES_EQUAL(0.0, max_err[0], 0.0);
  DOUBLES_EQUAL(0.0, max_err[1], 0.0);
  // The sweep really reached the bound's neighbourhood (rounding happened), so the check is not vacuous.
  CHECK(max_err[2] > 0.45);
  CHECK(max_err[3] > 0.45);
}

TEST(Fixed, RandomQ30AndFormatChangeAgainstDouble) {
  Rng rng;
  rng.s = 12345;
  for (int n = 0; n < 20000; ++n) {
    const q30 a = q30::from_raw(rng.raw()), b = q30::from_raw(rng.raw());
    const double ex = a.to_double() * b.to_double();
    if (ex < 2.0 - 1e-9 && ex > -2.0) CHECK(err_lsb(a * b, ex) <= kHalfLsb);
    CHECK(err_lsb(a.to<16>(), a.to_double()) <= 0.5);
    const q16 c = q16::from_raw(rng.raw());
    const double cx = c.to_double();
    if (cx >= 2.0) LONGS_EQUAL(kMax, c.to<30>().raw());
    else if (cx < -2.0) LONGS_EQUAL(kMin, c.to<30>().raw());
    else LONGS_EQUAL(0, static_cast<long>(err_lsb(c.to<30>(), cx)));  // widening is exact
    // ratio(num, den) agrees with the exact quotient.
    const std::int64_t num = rng.raw(), den = rng.raw();
    if (den != 0) {
      const double q = static_cast<double>(num) / static_cast<double>(den);
      if (q < 32767.9 && q > -32767.9) CHECK(err_lsb(q16::ratio(num, den), q) <= kHalfLsb);
    }
  }
}

// The branch-free shr_round and sat32 (fixed.hpp) against their definitions written out: every
// shift, the ties on both signs, the int32 edges and random 64-bit values.
namespace {
std::int64_t shr_round_reference(std::int64_t v, int s) {
  const std::int64_t half = std::int64_t{1} << (s - 1);
  return v >= 0 ? (v + half) >> s : -((-v + half) >> s);
}
std::int32_t sat32_reference(std::int64_t v) {
  if (v > kMax) return kMax;
  if (v < kMin) return kMin;
  return static_cast<std::int32_t>(v);
}
}  // namespace

TEST(Fixed, BranchFreeRoundingEqualsDefinition) {
  Rng rng;
  for (int s = 1; s <= 62; ++s) {
    const std::int64_t unit = std::int64_t{1} << s, half = unit >> 1;
    const std::int64_t kmax = s <= 59 ? 3 : 0;  // keeps |v| + half inside int64 (both forms' precondition)
    for (std::int64_t k = -kmax; k <= kmax; ++k)
      for (std::int64_t d : {-half - 1, -half, -half + 1, std::int64_t{-1}, std::int64_t{0}, std::int64_t{1},
                             half - 1, half, half + 1}) {
        const std::int64_t v = k * unit + d;
        CHECK_EQUAL(shr_round_reference(v, s), detail::shr_round(v, s));
      }
    for (int i = 0; i < 300; ++i) {
      const auto v = static_cast<std::int64_t>(rng.next() >> 2) - (std::int64_t{1} << 61);  // |v| + half fits
      CHECK_EQUAL(shr_round_reference(v, s), detail::shr_round(v, s));
    }
  }
  for (std::int64_t v : {std::int64_t{kMax}, std::int64_t{kMax} + 1, std::int64_t{kMin}, std::int64_t{kMin} - 1,
                         std::int64_t{0}, std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::min(),
                         std::int64_t{1} << 32, -(std::int64_t{1} << 32), (std::int64_t{1} << 32) - 1})
    CHECK_EQUAL(sat32_reference(v), detail::sat32(v));
  for (int i = 0; i < 2000; ++i) {
    const auto v = static_cast<std::int64_t>(rng.next()) >> (i % 40);
    CHECK_EQUAL(sat32_reference(v), detail::sat32(v));
  }
}

// mul64 / mac64 / umul64 are SMULL / SMLAL / UMULL by name on the Cortex-M (inline asm) and plain
// C elsewhere: on the target this checks the asm against the C products (the test image runs them
// at run time), on the host it checks the C path; extremes included.
TEST(Fixed, WideningMultipliesAreExactProducts) {
  Rng rng;
  const std::int32_t edge[] = {kMin, kMin + 1, -1, 0, 1, kMax - 1, kMax};
  for (std::int32_t a : edge)
    for (std::int32_t b : edge) {
      CHECK_EQUAL(std::int64_t{a} * b, detail::mul64(a, b));
      CHECK_EQUAL(std::int64_t{a} * b + 12345, detail::mac64(12345, a, b));
      CHECK_EQUAL(std::uint64_t{static_cast<std::uint32_t>(a)} * static_cast<std::uint32_t>(b),
                  detail::umul64(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b)));
    }
  for (int i = 0; i < 20000; ++i) {
    const auto a = static_cast<std::int32_t>(rng.next()), b = static_cast<std::int32_t>(rng.next());
    const auto acc = static_cast<std::int64_t>(rng.next() >> 2) - (std::int64_t{1} << 61);
    CHECK_EQUAL(std::int64_t{a} * b, detail::mul64(a, b));
    CHECK_EQUAL(acc + std::int64_t{a} * b, detail::mac64(acc, a, b));
    CHECK_EQUAL(std::uint64_t{static_cast<std::uint32_t>(a)} * static_cast<std::uint32_t>(b),
                detail::umul64(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b)));
  }
  static_assert(detail::mul64(-3, 5) == -15 && detail::mac64(1, 2, 3) == 7 && detail::umul64(4, 5) == 20);
}
