// The speed gain loop's correction limit (speed_gain.hpp, eq. 12): u_limit = v_base * tc * lambda_v(|e|),
// at both ends of the |e| axis, beyond it, between its points, disabled, and at Q15.16's limits.
#include <cmath>
#include <cstdint>

#include "firmware/control/defaults.hpp"
#include "firmware/control/speed_gain.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::control;
using namespace bf::fx::literals;
using bf::fx::q16;

namespace {
constexpr double kLsb = 1.0 / 65536.0;
const SpeedGainConfig kCfg = default_speed_gain_config();
double per_cycle(const SpeedGainConfig& c) { return c.v_base_mm_s.to_double() * c.tc_us * 1e-6; }
// v_base * tc is rounded once (0.5 LSB), then scaled by lambda and rounded again.
double tol(q16 lambda) { return (0.5 * lambda.to_double() + 0.5 + 1e-9) * kLsb; }
}  // namespace

TEST_GROUP(SpeedGain){};

TEST(SpeedGain, EndsOfTheAxis) {
  q16 lambda{};
  q16 lim = correction_limit(kCfg, q16::zero(), &lambda);
  LONGS_EQUAL(kCfg.lambda_v[0].raw(), lambda.raw());
  DOUBLES_EQUAL(per_cycle(kCfg) * kCfg.lambda_v[0].to_double(), lim.to_double(), tol(lambda));
  for (q16 e : {kCfg.abs_e.points[6], kCfg.abs_e.points[6] * 2, q16::max(), q16::min(), -kCfg.abs_e.points[6]}) {
    lim = correction_limit(kCfg, e, &lambda);
    LONGS_EQUAL(kCfg.lambda_v[6].raw(), lambda.raw());
    DOUBLES_EQUAL(per_cycle(kCfg) * kCfg.lambda_v[6].to_double(), lim.to_double(), tol(lambda));
  }
  // 25 mm/s at 4 ms = 0.1 mm per cycle (rounded to the nearest LSB once).
  SpeedGainConfig c = kCfg;
  c.v_base_mm_s = 25_q16;
  c.tc_us = 4000;
  c.lambda_v.fill(q16::one());
  LONGS_EQUAL(6554, correction_limit(c, 3_q16).raw());
  c.tc_us = 12000;
  LONGS_EQUAL(19661, correction_limit(c, 3_q16).raw());
}

TEST(SpeedGain, SignOfTheErrorDoesNotMatter) {
  for (int i = 0; i < 400; ++i) {
    const q16 e = q16::from_raw(i * 2731);
    LONGS_EQUAL(correction_limit(kCfg, e).raw(), correction_limit(kCfg, -e).raw());
  }
}

TEST(SpeedGain, InterpolatesBetweenPointsAndNeverDecreases) {
  q16 prev = q16::zero();
  for (int i = 0; i <= 1500; ++i) {
    const q16 e = q16::from_raw(i * 655);  // 0 .. 15 N
    q16 lambda{};
    const q16 lim = correction_limit(kCfg, e, &lambda);
    // Reference: piecewise-linear lambda over the clamped |e|.
    const auto& p = kCfg.abs_e.points;
    const double x = std::fmin(e.to_double(), p[6].to_double());
    std::size_t k = 0;
    while (k < 5 && x >= p[k + 1].to_double()) ++k;
    const double t = (x - p[k].to_double()) / (p[k + 1].to_double() - p[k].to_double());
    const double ref = kCfg.lambda_v[k].to_double() + t * (kCfg.lambda_v[k + 1].to_double() - kCfg.lambda_v[k].to_double());
    DOUBLES_EQUAL(ref, lambda.to_double(), 1.0 * kLsb);
    CHECK(lim >= prev);  // default lambdas rise with |e|
    prev = lim;
  }
}

TEST(SpeedGain, DisabledMeansUnitLambda) {
  SpeedGainConfig c = kCfg;
  c.enabled = false;
  q16 lambda{};
  for (q16 e : {0_q16, 5_q16, 100_q16}) {
    const q16 lim = correction_limit(c, e, &lambda);
    LONGS_EQUAL(q16::one().raw(), lambda.raw());
    DOUBLES_EQUAL(per_cycle(c), lim.to_double(), tol(lambda));
  }
  LONGS_EQUAL(correction_limit(c, 0_q16).raw(), correction_limit(c, 1000_q16).raw());
}

TEST(SpeedGain, SaturatesAtTheRangeLimit) {
  SpeedGainConfig c = kCfg;
  c.v_base_mm_s = q16::max();
  c.tc_us = 100000;  // 32768 mm/s * 0.1 s = 3276.8 mm
  c.lambda_v.fill(20_q16);
  LONGS_EQUAL(q16::max().raw(), correction_limit(c, 50_q16).raw());  // 65536 mm does not fit: saturates
  c.lambda_v.fill(q16::one());
  DOUBLES_EQUAL(3276.8, correction_limit(c, 50_q16).to_double(), 1.0 * kLsb);
}

TEST(SpeedGain, ValidRejectsBrokenConfigs) {
  CHECK(valid(kCfg));
  SpeedGainConfig c = kCfg;
  c.lambda_v[3] = 0.99_q16;
  CHECK_FALSE(valid(c));
  c = kCfg;
  c.lambda_v[6] = 10_q16;
  CHECK(valid(c));
  c.lambda_v[6] = 10_q16 + q16::from_raw(1);
  CHECK_FALSE(valid(c));
  c = kCfg;
  c.v_base_mm_s = q16::zero();
  CHECK_FALSE(valid(c));
  c = kCfg;
  c.tc_us = 0;
  CHECK_FALSE(valid(c));
  c.tc_us = 100001;
  CHECK_FALSE(valid(c));
  c = kCfg;
  CHECK(c.abs_e.set_points({1_q16, 2_q16, 3_q16, 4_q16, 5_q16, 6_q16, 7_q16}));  // |e| axis must start at 0
  CHECK_FALSE(valid(c));
  c = kCfg;
  c.abs_e.points[2] = c.abs_e.points[1];  // edited without set_points
  CHECK_FALSE(valid(c));
}
