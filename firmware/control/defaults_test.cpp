// The default rule bases against the paper's stated principles (§3.1, Tables 1 and 2), not against
// their exact entries: the tables may be retuned, the principles may not change.
#include <cstdint>

#include "firmware/control/defaults.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::control;
using namespace bf::fx::literals;
using bf::fx::q16;

namespace {

const FuzzyPidConfig kCfg = default_fuzzy_pid_config();

q16 fc1(const FuzzyOutput& o, q16 e, q16 ec) { return infer(o, fuzzify(kCfg.fc1_e, e), fuzzify(kCfg.fc1_ec, ec)); }
q16 fc2(const FuzzyOutput& o, q16 e, q16 ec) { return infer(o, fuzzify(kCfg.fc2_e, e), fuzzify(kCfg.fc2_ec, ec)); }

// ec values across FC1's domain and beyond, at and between the peaks.
q16 ec_at(int k) { return q16::from_raw(k * (1 << 14)); }  // k/4 N
constexpr int kEcSteps = 48;                               // +-12 N

}  // namespace

TEST_GROUP(DefaultRules){};

TEST(DefaultRules, ConfigIsValid) {
  CHECK(valid(kCfg));
  CHECK(valid(default_speed_gain_config()));
  CHECK(valid(fixed_gain_config(0.35_q16, 0.2_q16, 0.1_q16)));
}

// Sign symmetry: the principles depend on |e|, |ec| and on converging vs diverging, never on which side
// of the reference the force is, so T[i][j] == T[6-i][6-j] and the domains are symmetric about 0.
TEST(DefaultRules, TablesAreEvenSymmetric) {
  for (const FuzzyOutput* o : {&kCfg.dkp, &kCfg.dki, &kCfg.dkd, &kCfg.lambda_p, &kCfg.lambda_d})
    for (std::size_t i = 0; i < kTerms; ++i)
      for (std::size_t j = 0; j < kTerms; ++j) LONGS_EQUAL(o->rules[i][j], o->rules[6 - i][6 - j]);
  for (const FuzzyAxis* a : {&kCfg.fc1_e, &kCfg.fc1_ec, &kCfg.fc2_e, &kCfg.fc2_ec})
    for (std::size_t i = 0; i < kTerms; ++i) LONGS_EQUAL(a->points[i].raw(), -a->points[6 - i].raw());
  // Hence the inferred outputs are even functions of (e, ec) (up to rounding).
  for (int i = -60; i <= 60; ++i)
    for (int k = -kEcSteps; k <= kEcSteps; ++k) {
      const q16 e = q16::from_raw(i * (1 << 14) + 123), ec = ec_at(k);
      for (const FuzzyOutput* o : {&kCfg.dkp, &kCfg.dki, &kCfg.dkd})
        CHECK(bf::fx::abs(fc1(*o, e, ec) - fc1(*o, -e, -ec)).raw() <= 2);
      for (const FuzzyOutput* o : {&kCfg.lambda_p, &kCfg.lambda_d})
        CHECK(bf::fx::abs(fc2(*o, e * 3, ec * 2) - fc2(*o, -(e * 3), -(ec * 2))).raw() <= 2);
    }
}

// Large |e| (at or beyond FC1's domain edge): Table 1's NB row and column, Ki = Ki0 + dKi(NB) for
// every ec. (The paper's base cancelled Ki there, Ki0 = -dKi(NB); the tuned base keeps most of its
// Ki: the correction is the integral of u, and I follows the surface's slope: docs/controller.md.)
TEST(DefaultRules, LargeErrorLowersTheIntegralGainByItsFullRange) {
  const q16 edge = kCfg.fc1_e.points[PB];
  const q16 lowest = kCfg.base.ki + kCfg.dki.singletons[NB];
  for (q16 e : {edge, edge + q16::from_raw(1), edge * 2, 1000_q16})
    for (int k = -kEcSteps; k <= kEcSteps; ++k) {
      LONGS_EQUAL(lowest.raw(), (kCfg.base.ki + fc1(kCfg.dki, e, ec_at(k))).raw());
      LONGS_EQUAL(lowest.raw(), (kCfg.base.ki + fc1(kCfg.dki, -e, ec_at(k))).raw());
    }
}

// Large |e|: a large Kp (at least the PM increment) and a large Kd (at least what any small error gets).
TEST(DefaultRules, LargeErrorRaisesKpAndKd) {
  const q16 edge = kCfg.fc1_e.points[PB], small = kCfg.fc1_e.points[PS];
  for (int k = -kEcSteps; k <= kEcSteps; ++k) {
    const q16 ec = ec_at(k);
    for (q16 e : {edge, -edge, edge * 3}) {
      CHECK(fc1(kCfg.dkp, e, ec) >= kCfg.dkp.singletons[PM]);
      const q16 dkd_large = fc1(kCfg.dkd, e, ec);
      CHECK(dkd_large > q16::zero());
      for (int i = -16; i <= 16; ++i) {
        const q16 es = q16::from_raw(static_cast<std::int32_t>((std::int64_t{small.raw()} * i) / 16));
        CHECK(dkd_large >= fc1(kCfg.dkd, es, ec));
      }
    }
  }
}

// Small |e| (and small |ec|): "the smaller Kp and Ki are chosen": Kp no larger than what a large error
// gets and below the PB increment reserved for large errors; Ki within one PS step of Ki0 and > 0, so
// the steady-state error is still integrated away. Medium |e|: Kp no larger than for a large error.
TEST(DefaultRules, SmallAndMediumErrorsKeepKpModerate) {
  const q16 ps_e = kCfg.fc1_e.points[PS], ps_ec = kCfg.fc1_ec.points[PS], edge = kCfg.fc1_e.points[PB];
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) {
      const q16 e = q16::from_raw(static_cast<std::int32_t>((std::int64_t{ps_e.raw()} * i) / 20));
      const q16 ec = q16::from_raw(static_cast<std::int32_t>((std::int64_t{ps_ec.raw()} * j) / 20));
      const q16 dkp = fc1(kCfg.dkp, e, ec);
      CHECK(bf::fx::abs(dkp) <= kCfg.dkp.singletons[PM]);
      CHECK(dkp <= fc1(kCfg.dkp, edge, ec) && dkp <= fc1(kCfg.dkp, -edge, ec));
      CHECK(bf::fx::abs(fc1(kCfg.dki, e, ec)) <= kCfg.dki.singletons[PS]);
      CHECK(kCfg.base.ki + fc1(kCfg.dki, e, ec) > q16::zero());
    }
  const q16 pm = kCfg.fc1_e.points[PM];
  for (int k = -kEcSteps; k <= kEcSteps; ++k) {
    CHECK(fc1(kCfg.dkp, pm, ec_at(k)) <= fc1(kCfg.dkp, edge, ec_at(k)));
    CHECK(fc1(kCfg.dkp, -pm, ec_at(k)) <= fc1(kCfg.dkp, -edge, ec_at(k)));
  }
}

// Small |e|: "when |ec| is larger, smaller Kd; when |ec| is smaller, medium Kd".
TEST(DefaultRules, SmallErrorKdFallsWithLargeEc) {
  const q16 ec_edge = kCfg.fc1_ec.points[PB];
  for (int i = -8; i <= 8; ++i) {
    const q16 e = q16::from_raw(static_cast<std::int32_t>((std::int64_t{kCfg.fc1_e.points[PS].raw()} * i) / 8));
    CHECK(fc1(kCfg.dkd, e, q16::zero()) >= fc1(kCfg.dkd, e, ec_edge));
    CHECK(fc1(kCfg.dkd, e, q16::zero()) >= fc1(kCfg.dkd, e, -ec_edge));
  }
}

// FC1 alone stays within the paper's gain ranges: Kp0 + dKp, Ki0 + dKi, Kd0 + dKd inside gain_min..max.
TEST(DefaultRules, Fc1GainsStayInTheirRanges) {
  for (int i = -40; i <= 40; ++i)
    for (int k = -kEcSteps; k <= kEcSteps; ++k) {
      const q16 e = q16::from_raw(i * (1 << 14)), ec = ec_at(k);
      const q16 kp = kCfg.base.kp + fc1(kCfg.dkp, e, ec), ki = kCfg.base.ki + fc1(kCfg.dki, e, ec),
                kd = kCfg.base.kd + fc1(kCfg.dkd, e, ec);
      CHECK(kp >= kCfg.gain_min.kp && kp <= kCfg.gain_max.kp);
      CHECK(ki >= kCfg.gain_min.ki && ki <= kCfg.gain_max.ki);
      CHECK(kd >= kCfg.gain_min.kd && kd <= kCfg.gain_max.kd);
    }
}

// FC2 only ever boosts (lambda >= 1), and far from the reference a diverging error gets at least the Kp
// boost of a fast-converging one, which in turn gets at least the Kd boost (braking the approach).
TEST(DefaultRules, Fc2BoostsAndBrakes) {
  for (const FuzzyOutput* o : {&kCfg.lambda_p, &kCfg.lambda_d})
    for (auto s : o->singletons) CHECK(s >= q16::one());
  const q16 far = kCfg.fc2_e.points[PB], fast = kCfg.fc2_ec.points[PB];
  for (q16 e : {far, far * 2}) {
    // e > 0 (too little force): diverging = ec > 0, converging = ec < 0; mirrored for e < 0.
    CHECK(fc2(kCfg.lambda_p, e, fast) >= fc2(kCfg.lambda_p, e, -fast));
    CHECK(fc2(kCfg.lambda_p, -e, -fast) >= fc2(kCfg.lambda_p, -e, fast));
    CHECK(fc2(kCfg.lambda_d, e, -fast) >= fc2(kCfg.lambda_d, e, fast));
    CHECK(fc2(kCfg.lambda_d, -e, fast) >= fc2(kCfg.lambda_d, -e, -fast));
  }
  // The switch engages where FC1's domain ends (eq. 13) and its hysteresis is below that.
  CHECK(kCfg.delta_on <= kCfg.fc1_e.points[PB]);
  CHECK(kCfg.delta_off < kCfg.delta_on);
}
