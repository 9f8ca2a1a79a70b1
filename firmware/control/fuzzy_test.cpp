// Fuzzy inference (fuzzy.hpp) against its definition: triangular terms whose feet are the
// neighbours' peaks, clamping at the domain edges, and a zero-order TSK weighted average over ALL 49
// rules computed in double. The firmware's 4-rule bilinear shortcut must agree with the full
// definition everywhere, including beyond the domains.
#include <array>
#include <cmath>
#include <cstdint>

#include "firmware/control/fuzzy.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::control;
using namespace bf::fx::literals;
using bf::fx::q16;
using bf::fx::q30;

namespace {

std::array<q16, kTerms> pts(double a, double b, double c, double d, double e, double f, double g) {
  return {q16::from_double(a), q16::from_double(b), q16::from_double(c), q16::from_double(d),
          q16::from_double(e), q16::from_double(f), q16::from_double(g)};
}

// Used for file-scope constants too (no CHECK outside a test): the axes below are valid by construction,
// and SetPointsRejectsBadAxes tests set_points itself.
FuzzyAxis axis(const std::array<q16, kTerms>& p) {
  FuzzyAxis a{};
  (void)a.set_points(p);
  return a;
}

// Membership of term t as the firmware reports it.
double mu(const Membership& m, std::size_t t) {
  const double w = m.w.to_double();
  if (t == m.lo) return 1.0 - w;
  if (t == m.lo + 1u) return w;
  return 0.0;
}

// Membership of term t by definition (double): triangle (p[t-1], p[t], p[t+1]), outer terms as
// shoulders, input clamped to the domain.
double mu_ref(const FuzzyAxis& a, std::size_t t, double x) {
  const auto p = [&](std::size_t i) { return a.points[i].to_double(); };
  x = std::fmin(std::fmax(x, p(0)), p(kTerms - 1));
  if (t > 0 && x < p(t)) return x <= p(t - 1) ? 0.0 : (x - p(t - 1)) / (p(t) - p(t - 1));
  if (t + 1 < kTerms && x > p(t)) return x >= p(t + 1) ? 0.0 : (p(t + 1) - x) / (p(t + 1) - p(t));
  return (t == 0 && x <= p(0)) || (t + 1 == kTerms && x >= p(t)) || x == p(t) ? 1.0 : 0.0;
}

// Zero-order TSK over all 49 rules, product AND, weighted average (the general formula).
double infer_ref(const FuzzyOutput& o, const FuzzyAxis& ae, const FuzzyAxis& aec, double e, double ec) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < kTerms; ++i)
    for (std::size_t j = 0; j < kTerms; ++j) {
      const double w = mu_ref(ae, i, e) * mu_ref(aec, j, ec);
      num += w * o.singletons[static_cast<std::size_t>(o.rules[i][j])].to_double();
      den += w;
    }
  return num / den;
}

struct Rng {
  std::uint32_t s = 2463534242u;
  std::uint32_t next() {
    s ^= s << 13;
    s ^= s >> 17;
    s ^= s << 5;
    return s;
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * (next() / 4294967296.0); }
};

// An asymmetric axis with unequal gaps (catches index or gap mix-ups a uniform axis hides).
const FuzzyAxis kAxisE = axis(pts(-6, -4, -2.5, 0, 1, 3.75, 6));
const FuzzyAxis kAxisEc = axis(pts(-9, -6, -3, 0, 3, 6, 9));

FuzzyOutput scrambled_output() {
  FuzzyOutput o{};
  o.singletons = pts(-0.4, -0.27, -0.13, 0.0, 0.13, 0.27, 0.4);
  for (std::size_t i = 0; i < kTerms; ++i)
    for (std::size_t j = 0; j < kTerms; ++j) o.rules[i][j] = static_cast<std::int8_t>((i * 3 + j * 5 + i * j) % kTerms);
  return o;
}

}  // namespace

TEST_GROUP(Fuzzify){};

TEST(Fuzzify, PeaksHaveFullMembership) {
  for (std::size_t t = 0; t < kTerms; ++t) {
    const Membership m = fuzzify(kAxisE, kAxisE.points[t]);
    DOUBLES_EQUAL(1.0, mu(m, t), 0.0);
    for (std::size_t u = 0; u < kTerms; ++u)
      if (u != t) DOUBLES_EQUAL(0.0, mu(m, u), 0.0);
  }
}

TEST(Fuzzify, ClampsAtAndBeyondTheDomainEdges) {
  for (q16 x : {q16::min(), q16::from_int(-1000), q16::from_int(-6), q16::from_double(-6.0) - q16::from_raw(1)}) {
    const Membership m = fuzzify(kAxisE, x);
    DOUBLES_EQUAL(1.0, mu(m, NB), 0.0);
    DOUBLES_EQUAL(0.0, mu(m, NM), 0.0);
  }
  for (q16 x : {q16::max(), q16::from_int(1000), q16::from_int(6), q16::from_int(6) + q16::from_raw(1)}) {
    const Membership m = fuzzify(kAxisE, x);
    DOUBLES_EQUAL(1.0, mu(m, PB), 0.0);
    DOUBLES_EQUAL(0.0, mu(m, PM), 0.0);
  }
  // One LSB inside the edge: the neighbour starts to rise.
  const Membership in = fuzzify(kAxisE, q16::from_int(-6) + q16::from_raw(1));
  LONGS_EQUAL(0, in.lo);
  CHECK(in.w.raw() > 0);
}

TEST(Fuzzify, PartitionOfUnityAndTriangleShapes) {
  Rng rng;
  double max_err = 0;
  for (int n = 0; n < 20000; ++n) {
    const double x = rng.uniform(-9, 9);  // beyond the domain on both sides too
    const Membership m = fuzzify(kAxisE, q16::from_double(x));
    CHECK(m.w.raw() >= 0 && m.w.raw() <= q30::one_raw);
    CHECK(m.lo + 1u < kTerms);
    double sum = 0;
    for (std::size_t t = 0; t < kTerms; ++t) {
      sum += mu(m, t);
      max_err = std::fmax(max_err, std::fabs(mu(m, t) - mu_ref(kAxisE, t, q16::from_double(x).to_double())));
    }
    DOUBLES_EQUAL(1.0, sum, 1e-15);
  }
  // Q1.30 weights from a reciprocal rounded to Q30/16: error well below a Q16 output LSB.
  CHECK(max_err < 1e-7);
}

TEST(Fuzzify, MembershipIsMonotonicWithinEachGap) {
  for (std::size_t i = 0; i + 1 < kTerms; ++i) {
    std::int64_t prev = -1;
    for (std::int32_t r = kAxisE.points[i].raw(); r < kAxisE.points[i + 1].raw(); r += 97) {
      const Membership m = fuzzify(kAxisE, q16::from_raw(r));
      LONGS_EQUAL(i, m.lo);
      CHECK(m.w.raw() >= prev);
      prev = m.w.raw();
    }
  }
}

TEST(Fuzzify, SetPointsRejectsBadAxes) {
  FuzzyAxis a = kAxisE;
  CHECK_FALSE(a.set_points(pts(-6, -4, -2, 0, 0, 4, 6)));   // repeated point
  CHECK_FALSE(a.set_points(pts(-6, -4, -2, 1, 0, 4, 6)));   // decreasing
  CHECK_FALSE(a.set_points(pts(0, 0.05, 1, 2, 3, 4, 5)));   // gap below 1/16
  CHECK_FALSE(a.set_points({q16::min(), q16::zero(), q16::from_int(1), q16::from_int(2), q16::from_int(3),
                            q16::from_int(4), q16::max()}));  // NB..NM gap > INT32_MAX raw
  // A rejected axis is left unchanged.
  CHECK(a.points == kAxisE.points);
  CHECK(a.inv_gap == kAxisE.inv_gap);
  CHECK(a.set_points(pts(0, 0.0625, 1, 2, 3, 4, 5)));  // exactly 1/16: accepted
}

TEST(Fuzzify, RulesValid) {
  RuleTable r{};
  CHECK(rules_valid(r));
  r[3][4] = 7;
  CHECK_FALSE(rules_valid(r));
  r[3][4] = -1;
  CHECK_FALSE(rules_valid(r));
  r[3][4] = PB;
  CHECK(rules_valid(r));
}

TEST_GROUP(Infer){};

// The 4-rule shortcut equals the full 49-rule TSK weighted average (= bilinear interpolation of the
// table) on a random cloud that extends beyond both domains.
TEST(Infer, EqualsFullTskWeightedAverage) {
  const FuzzyOutput o = scrambled_output();
  Rng rng;
  double max_err = 0;
  for (int n = 0; n < 20000; ++n) {
    const q16 e = q16::from_double(rng.uniform(-8, 8)), ec = q16::from_double(rng.uniform(-12, 12));
    const q16 got = infer(o, fuzzify(kAxisE, e), fuzzify(kAxisEc, ec));
    const double ref = infer_ref(o, kAxisE, kAxisEc, e.to_double(), ec.to_double());
    max_err = std::fmax(max_err, std::fabs(got.to_double() - ref) * 65536.0);
  }
  // One rounding to Q16 (<= 0.5 LSB) over the four firing strengths, plus the Q30 strengths' own
  // error (2^-30 relative: far below an LSB here). Measured 0.500 (three chained lerps: 1.6 allowed).
  CHECK(max_err <= 0.51);
}

TEST(Infer, BilinearBetweenPeaks) {
  // Midway between four peaks the output is the mean of the four rule singletons.
  const FuzzyOutput o = scrambled_output();
  const q16 e = q16::from_double((kAxisE.points[1].to_double() + kAxisE.points[2].to_double()) / 2);
  const q16 ec = q16::from_double(-4.5);  // midway between ec NM (-6) and NS (-3)
  const auto s = [&](std::size_t i, std::size_t j) { return o.singletons[static_cast<std::size_t>(o.rules[i][j])].to_double(); };
  const double mean = (s(1, 1) + s(1, 2) + s(2, 1) + s(2, 2)) / 4;
  DOUBLES_EQUAL(mean, infer(o, fuzzify(kAxisE, e), fuzzify(kAxisEc, ec)).to_double(), 2.0 / 65536);
  // At a pair of peaks exactly one rule fires: its singleton, bit-exact.
  for (std::size_t i = 0; i < kTerms; ++i)
    for (std::size_t j = 0; j < kTerms; ++j)
      LONGS_EQUAL(o.singletons[static_cast<std::size_t>(o.rules[i][j])].raw(),
                  infer(o, fuzzify(kAxisE, kAxisE.points[i]), fuzzify(kAxisEc, kAxisEc.points[j])).raw());
}

// A weighted average never leaves the hull of the active singletons (no overshoot from rounding
// beyond 1 LSB), and a constant table gives its constant exactly, even at the extremes of Q15.16.
// (One weighted sum: the singletons may span the whole Q15.16 range.)
TEST(Infer, StaysWithinTheActiveSingletons) {
  const FuzzyOutput o = scrambled_output();
  Rng rng;
  for (int n = 0; n < 20000; ++n) {
    const q16 e = q16::from_double(rng.uniform(-7, 7)), ec = q16::from_double(rng.uniform(-10, 10));
    const Membership me = fuzzify(kAxisE, e), mc = fuzzify(kAxisEc, ec);
    std::int32_t lo = INT32_MAX, hi = INT32_MIN;
    for (std::size_t i = me.lo; i <= me.lo + 1u; ++i)
      for (std::size_t j = mc.lo; j <= mc.lo + 1u; ++j) {
        const std::int32_t v = o.singletons[static_cast<std::size_t>(o.rules[i][j])].raw();
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
      }
    const std::int32_t got = infer(o, me, mc).raw();
    CHECK(got >= lo - 1 && got <= hi + 1);
  }
  for (q16 c : {q16::min(), q16::max(), q16::from_raw(1), q16::from_raw(-1)}) {
    FuzzyOutput k{};
    k.singletons.fill(c);
    for (int n = 0; n < 200; ++n) {
      const q16 e = q16::from_double(rng.uniform(-7, 7)), ec = q16::from_double(rng.uniform(-10, 10));
      LONGS_EQUAL(c.raw(), infer(k, fuzzify(kAxisE, e), fuzzify(kAxisEc, ec)).raw());
    }
  }
}

TEST(Infer, OneInputMapInterpolates) {
  const auto s = pts(1, 1, 1.2, 1.5, 2, 2.5, 3);
  const FuzzyAxis a = axis(pts(0, 1, 2, 4, 6, 9, 12));
  Rng rng;
  for (int n = 0; n < 5000; ++n) {
    const q16 x = q16::from_double(rng.uniform(-2, 15));
    double ref = 0;
    for (std::size_t t = 0; t < kTerms; ++t) ref += mu_ref(a, t, x.to_double()) * s[t].to_double();
    DOUBLES_EQUAL(ref, infer1(s, fuzzify(a, x)).to_double(), 0.6 / 65536);
  }
  LONGS_EQUAL(s[0].raw(), infer1(s, fuzzify(a, q16::from_int(-5))).raw());
  LONGS_EQUAL(s[6].raw(), infer1(s, fuzzify(a, q16::from_int(50))).raw());
}

// The four firing strengths: non-negative and summing to exactly 1 (Q1.30) for any pair of
// memberships, the product one equal to the rounded we * wc, and at a pair of peaks one rule at 1.
TEST(Infer, FiringStrengthsArePartitionOfUnity) {
  Rng rng;
  for (int n = 0; n < 20000; ++n) {
    const Membership me = fuzzify(kAxisE, q16::from_double(rng.uniform(-8, 8)));
    const Membership mc = fuzzify(kAxisEc, q16::from_double(rng.uniform(-12, 12)));
    const FiringRules f = fire(me, mc);
    CHECK_EQUAL(me.lo, f.row);
    CHECK_EQUAL(mc.lo, f.col);
    std::int64_t sum = 0;
    for (std::int32_t w : f.w) {
      CHECK(w >= 0);
      sum += w;
    }
    CHECK_EQUAL(std::int64_t{q30::one_raw}, sum);
    LONGS_EQUAL((me.w * mc.w).raw(), f.w[3]);
  }
  const FiringRules at_peaks = fire(fuzzify(kAxisE, kAxisE.points[2]), fuzzify(kAxisEc, kAxisEc.points[4]));
  LONGS_EQUAL(q30::one_raw, at_peaks.w[0]);
  LONGS_EQUAL(0, at_peaks.w[1] | at_peaks.w[2] | at_peaks.w[3]);
}
