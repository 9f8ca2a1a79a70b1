// The delay-aware margin (loop_margin.hpp). Reference values come from the same characteristic
// polynomial evaluated in double precision (Schur-Cohn on doubles, bisection to 1e-12): for a
// proportional loop (Ki Tc = 0.001) with one cycle of delay and 4 ms lags at 4 ms, K L_crit = 0.72442.
#include "firmware/control/loop_margin.hpp"

#include "firmware/control/defaults.hpp"
#include "firmware/control/stability.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::control;
using namespace bf::fx::literals;
using bf::fx::q16;

namespace {
LoopModel unit_loop(std::uint8_t delay) {
  LoopModel m;
  m.delay_cycles = delay;
  m.stiffness_n_per_mm = 1_q16;
  m.output_unit_mm = 1_q16;  // the gain is then K L directly
  return m;
}
// A (nearly) proportional loop: a small Ki (Ki Tc = 0.001) keeps the integrator pair off z = 1.
PidGains p_only(q16 kp) { return {kp, 0.25_q16, q16::zero()}; }
}  // namespace

TEST_GROUP(LoopMargin){};

TEST(LoopMargin, ExpMatchesReference) {
  // exp(-1) = 0.36787944, exp(-0.25) = 0.77880078, exp(-5) = 0.00673795 (Q30: 1e-9 LSB).
  DOUBLES_EQUAL(0.36787944, detail::exp_neg_q30(1 << 16) / 1073741824.0, 2e-8);
  DOUBLES_EQUAL(0.77880078, detail::exp_neg_q30(1 << 14) / 1073741824.0, 2e-8);
  DOUBLES_EQUAL(0.00673795, detail::exp_neg_q30(5 << 16) / 1073741824.0, 2e-8);
  LONGS_EQUAL(1 << 30, detail::exp_neg_q30(0));
}

TEST(LoopMargin, CriticalGainOfTheDelayedProportionalLoop) {
  // K L_crit from the double-precision reference: 0.72442 (1 cycle), 0.46586 (2), 0.34896 (3).
  DOUBLES_EQUAL(0.72442, loop_margin(p_only(1_q16), unit_loop(1), 0_q16).gain_margin.to_double(), 2e-3);
  DOUBLES_EQUAL(0.46586, loop_margin(p_only(1_q16), unit_loop(2), 0_q16).gain_margin.to_double(), 2e-3);
  DOUBLES_EQUAL(0.34896, loop_margin(p_only(1_q16), unit_loop(3), 0_q16).gain_margin.to_double(), 2e-3);
  // No lags at all: the integrator with one cycle of delay, stable for K L < 1.
  LoopModel bare = unit_loop(1);
  bare.robot_lag_us = bare.sensing_lag_us = 0;
  DOUBLES_EQUAL(1.0, loop_margin(p_only(1_q16), bare, 0_q16).gain_margin.to_double(), 1e-2);
}

TEST(LoopMargin, MarginShrinksWithDelay) {
  const PidGains trad{0.2_q16, 0.24_q16, 0.1_q16};
  LoopModel m;  // 15 N/mm, 0.1 mm units, 4 ms lags
  q16 last = q16::max();
  for (std::uint8_t d = 1; d <= 4; ++d) {
    m.delay_cycles = d;
    const q16 g = loop_margin(trad, m, 0_q16).gain_margin;
    CHECK(g < last);
    last = g;
  }
  // The traditional PID: g_crit 2.77 at one cycle (double reference), 1.71 at two, 0.99 at four.
  m.delay_cycles = 1;
  DOUBLES_EQUAL(2.769, loop_margin(trad, m, 0_q16).gain_margin.to_double(), 5e-3);
  CHECK(loop_margin(trad, m, 0.2_q16).stable);
  m.delay_cycles = 2;
  DOUBLES_EQUAL(1.705, loop_margin(trad, m, 0_q16).gain_margin.to_double(), 5e-3);
  CHECK(loop_margin(trad, m, 0.2_q16).stable);
  m.delay_cycles = 4;
  CHECK_FALSE(loop_margin(trad, m, 0.2_q16).stable);
}

TEST(LoopMargin, TheOldFc2CeilingIsRefusedThoughEq21PassesIt) {
  // The dual configuration shipped before issue part 3: FC1 dKp up to 0.4, FC2 lambda_p up to 2.2,
  // Kp ceiling 0.98 (K L = 1.47 per cycle at 15 N/mm): inside eq. 21 (K L < 2) with 26 % to spare,
  // yet the delayed loop is stable only up to 0.57 times those gains.
  FuzzyPidConfig old = default_fuzzy_pid_config();
  old.base = {0.1_q16, 0.24_q16, 0.05_q16};
  old.fc1_e = make_axis({-6_q16, -4_q16, -2_q16, 0_q16, 2_q16, 4_q16, 6_q16});
  old.fc1_ec = make_axis({-9_q16, -6_q16, -3_q16, 0_q16, 3_q16, 6_q16, 9_q16});
  old.dki.singletons = {-0.24_q16, -0.16_q16, -0.08_q16, 0_q16, 0.08_q16, 0.16_q16, 0.24_q16};
  old.dkd.singletons = {-0.3_q16, -0.2_q16, -0.1_q16, 0_q16, 0.1_q16, 0.2_q16, 0.3_q16};
  old.gain_min = {-0.3_q16, 0_q16, -0.15_q16};
  old.i_limit = 0.05_q16;
  old.dkp.singletons = {-0.4_q16, -0.27_q16, -0.13_q16, 0_q16, 0.13_q16, 0.27_q16, 0.4_q16};
  old.lambda_p.singletons = {2.2_q16, 2.0_q16, 1.8_q16, 1.6_q16, 1.4_q16, 1.2_q16, 1.0_q16};
  old.gain_max = {0.98_q16, 0.48_q16, 0.65_q16};
  const LoopModel m;  // 15 N/mm, 0.1 mm units, one cycle of delay, 4 ms lags
  CHECK(check_stability(old, m.stiffness_n_per_mm, 0.2_q16).stable);
  const MarginVerdict v = check_loop_margin(old, m, 0.2_q16);
  CHECK_FALSE(v.stable);
  DOUBLES_EQUAL(0.522, v.gain_margin.to_double(), 5e-3);  // the corner Kp 0.98, Kd 0.15 (0.575 at Kd 0.65)
  // The shipped default passes both, with the required 20 %.
  const FuzzyPidConfig now = default_fuzzy_pid_config();
  CHECK(check_stability(now, m.stiffness_n_per_mm, 0.2_q16).stable);
  CHECK(check_loop_margin(now, m, 0.2_q16).stable);
}

TEST(LoopMargin, AGoodFixedPidIsAcceptedAStiffWheelRefused) {
  const PidGains trad{0.2_q16, 0.24_q16, 0.1_q16};
  LoopModel m;
  CHECK(loop_margin(trad, m, 0.2_q16).stable);
  m.stiffness_n_per_mm = 30_q16;  // twice the loop gain: g_crit 1.38, still inside
  CHECK(loop_margin(trad, m, 0.2_q16).stable);
  m.stiffness_n_per_mm = 60_q16;  // four times: g_crit 0.69, the ringing the cell simulation shows
  CHECK_FALSE(loop_margin(trad, m, 0.2_q16).stable);
  CHECK_FALSE(loop_stable(trad, m));
}

TEST(LoopMargin, SlowerLagsLowerTheMargin) {
  const PidGains trad{0.2_q16, 0.24_q16, 0.1_q16};
  LoopModel m;
  const q16 g4 = loop_margin(trad, m, 0_q16).gain_margin;
  m.sensing_lag_us = 8000;
  CHECK(loop_margin(trad, m, 0_q16).gain_margin < g4);
  // A proportional loop: 4 ms lags cost 28 % of the bare delayed integrator's K L < 1.
  LoopModel u = unit_loop(1);
  const q16 lagged = loop_margin(p_only(1_q16), u, 0_q16).gain_margin;
  u.robot_lag_us = u.sensing_lag_us = 0;
  CHECK(lagged < loop_margin(p_only(1_q16), u, 0_q16).gain_margin);
}

TEST(LoopMargin, OutOfRangeModelsAreNeverStable) {
  LoopModel m;
  m.delay_cycles = kMaxDelayCycles + 1;
  CHECK_FALSE(loop_stable({0.1_q16, 0.24_q16, 0.05_q16}, m));
  m = LoopModel{};
  m.tc_us = 0;
  CHECK_FALSE(loop_stable({0.1_q16, 0.24_q16, 0.05_q16}, m));
  // A huge gain: refused, not overflowed.
  CHECK_FALSE(loop_stable({10_q16, 10_q16, 10_q16}, LoopModel{}));
}
