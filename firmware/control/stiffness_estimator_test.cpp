// The stiffness estimator (stiffness_estimator.hpp) against a spring driven by the estimator's own
// bookkeeping: F[k] = L * z[k - D] (+ noise / a disturbance), z the commanded motion.
#include "firmware/control/stiffness_estimator.hpp"

#include <cstdint>

#include <CppUTest/TestHarness.h>

using namespace bf::control;
using namespace bf::fx::literals;
using bf::fx::q16;

namespace {
struct Spring {
  StiffnessEstimatorConfig c{};
  StiffnessEstimatorState s{};
  double l = 15, f0 = 0;
  std::array<double, 64> z{};  // commanded motion history (newest at k)
  int k = 0;
  std::uint32_t rng = 12345;
  double noise_n = 0;
  Spring() {
    c.enabled = true;
    reset(s, 15_q16);
  }
  double noise() {
    rng = rng * 1664525u + 1013904223u;
    return noise_n * ((static_cast<double>(rng >> 8) / 16777216.0) * 2 - 1);
  }
  // One cycle: the force answers the command of lag_cycles ago; then the new command.
  q16 cycle(double press_mm) {
    const double z_then = k >= c.lag_cycles ? z[static_cast<std::size_t>((k - c.lag_cycles) % 64)] : 0.0;
    const q16 scale = observe(c, s, q16::from_double(f0 + l * z_then + noise()), 15_q16);
    commanded(s, q16::from_double(press_mm));
    z[static_cast<std::size_t>((k + 1) % 64)] = z[static_cast<std::size_t>(k % 64)] + press_mm;
    ++k;
    return scale;
  }
};
}  // namespace

TEST_GROUP(StiffnessEstimator){};

TEST(StiffnessEstimator, DisabledIsScaleOne) {
  Spring sp;
  sp.c.enabled = false;
  sp.l = 60;
  for (int i = 0; i < 100; ++i) LONGS_EQUAL(q16::one().raw(), sp.cycle(0.01).raw());
}

TEST(StiffnessEstimator, FindsTheStiffnessOfAnApproachFrom5To60) {
  for (const bool raise : {false, true}) {
    for (const double l : {5.0, 15.0, 30.0, 60.0}) {
      Spring sp;
      sp.c.raise_gains = raise;
      sp.l = l;
      q16 scale{};
      for (int i = 0; i < 400; ++i) scale = sp.cycle(0.02);  // pressing at 5 mm/s
      DOUBLES_EQUAL(l, sp.s.estimate.to_double(), 0.02 * l);
      // By default a softer wheel keeps the gains as designed; a stiffer one always cools them.
      const double expected = raise || l > 15 ? 15.0 / l : 1.0;
      DOUBLES_EQUAL(expected, scale.to_double(), 0.03 * expected);
    }
  }
}

TEST(StiffnessEstimator, SmallExcitationLeavesTheEstimateAlone) {
  Spring sp;
  sp.l = 60;
  sp.noise_n = 0.4;  // noise and a robot that hardly moves: 0.001 mm per cycle
  for (int i = 0; i < 200; ++i) sp.cycle(0.001 * ((i / 5) % 2 ? 1 : -1));
  LONGS_EQUAL(0, sp.s.samples);
  LONGS_EQUAL((15_q16).raw(), sp.s.estimate.raw());
}

TEST(StiffnessEstimator, ClosedLoopCancellationIsNotReadAsASoftWheel) {
  // The correction cancels a surface change: z moves 0.1 mm, the force stays put (dF = 0).
  Spring sp;
  sp.l = 0;  // no force change from the motion at all
  sp.f0 = 15;
  for (int i = 0; i < 100; ++i) sp.cycle(0.01);
  LONGS_EQUAL(0, sp.s.samples);
  LONGS_EQUAL((15_q16).raw(), sp.s.estimate.raw());
}

TEST(StiffnessEstimator, SamplesAreClampedAndFiltered) {
  Spring sp;
  sp.l = 500;  // beyond max: clamped
  for (int i = 0; i < 400; ++i) sp.cycle(0.02);
  DOUBLES_EQUAL(sp.c.max_n_per_mm.to_double(), sp.s.estimate.to_double(), 0.01);
  // Noise on a 30 N/mm approach: the estimate stays within 10 %.
  Spring n;
  n.l = 30;
  n.noise_n = 0.3;
  for (int i = 0; i < 200; ++i) n.cycle(0.02 * (1 + (i / 20) % 2));
  DOUBLES_EQUAL(30.0, n.s.estimate.to_double(), 3.0);
}

TEST(StiffnessEstimator, FollowsAStiffnessStep) {
  Spring sp;
  sp.l = 15;
  for (int i = 0; i < 100; ++i) sp.cycle(0.02);
  DOUBLES_EQUAL(15.0, sp.s.estimate.to_double(), 0.3);
  sp.l = 30;
  sp.f0 = -15 * sp.z[static_cast<std::size_t>(sp.k % 64)];  // continuous force at the step
  for (int i = 0; i < 120; ++i) sp.cycle(0.02);
  DOUBLES_EQUAL(30.0, sp.s.estimate.to_double(), 1.0);
}

TEST(StiffnessEstimator, Validation) {
  StiffnessEstimatorConfig c{};
  CHECK(valid(c, 15_q16));
  CHECK_FALSE(valid(c, 1_q16));  // nominal below min
  c.window_cycles = 30;
  CHECK_FALSE(valid(c, 15_q16));
  c = {};
  c.max_n_per_mm = 200_q16;
  CHECK_FALSE(valid(c, 15_q16));
  c = {};
  c.alpha = 0_q16;
  CHECK_FALSE(valid(c, 15_q16));
  c = {};
  c.min_dz_mm = q16::from_raw(100);
  CHECK_FALSE(valid(c, 15_q16));
}

TEST(StiffnessEstimator, LearnsOnlyWhenTold) {
  Spring sp;
  sp.l = 60;
  for (int i = 0; i < 100; ++i) {
    const double z_then = sp.k >= sp.c.lag_cycles ? sp.z[static_cast<std::size_t>((sp.k - sp.c.lag_cycles) % 64)] : 0.0;
    (void)observe(sp.c, sp.s, q16::from_double(sp.l * z_then), 15_q16, false);
    commanded(sp.s, 0.02_q16);
    sp.z[static_cast<std::size_t>((sp.k + 1) % 64)] = sp.z[static_cast<std::size_t>(sp.k % 64)] + 0.02;
    ++sp.k;
  }
  LONGS_EQUAL(0, sp.s.samples);
  for (int i = 0; i < 250; ++i) sp.cycle(0.02);  // the history kept filling: learning starts at once
  DOUBLES_EQUAL(60.0, sp.s.estimate.to_double(), 1.0);
}

// The ringing watch: errors beyond 1.5 N changing sign every 2 cycles (a loop near its critical
// gain) fire it within a few periods: the estimate rises by 1.5 from the nominal and the gains
// cool by 1/1.5; it restarts and fires again if the ringing goes on.
TEST(StiffnessEstimator, RingingRaisesTheEstimateAndCoolsTheGains) {
  StiffnessEstimatorConfig c{};
  StiffnessEstimatorState s{};
  reset(s, 15_q16);
  int fired_at = -1;
  for (int k = 0; k < 40 && fired_at < 0; ++k) {
    (void)watch_ringing(c, s, (k / 2) % 2 != 0 ? 4_q16 : -4_q16, 15_q16);
    if (s.ring_fired == 1) fired_at = k;
  }
  CHECK(fired_at > 0 && fired_at < 12);
  DOUBLES_EQUAL(22.5, s.estimate.to_double(), 0.01);
  DOUBLES_EQUAL(1.0 / 1.5, s.gain_scale.to_double(), 0.002);
  for (int k = 0; k < 40; ++k) (void)watch_ringing(c, s, (k / 2) % 2 != 0 ? 4_q16 : -4_q16, 15_q16);
  CHECK(s.ring_fired >= 2);
  CHECK(s.gain_scale.to_double() < 0.45);
}

// What it must not read as ringing: a blade's deviation (large errors whose sign changes every 30
// cycles, 60 mm/s over a 2.5 mm wavelength), noise inside the band, and anything when it is off.
TEST(StiffnessEstimator, SlowLargeErrorsAndSmallFastOnesAreNotRinging) {
  StiffnessEstimatorConfig c{};
  StiffnessEstimatorState s{};
  reset(s, 15_q16);
  for (int k = 0; k < 3000; ++k) (void)watch_ringing(c, s, (k / 30) % 2 != 0 ? 6_q16 : -6_q16, 15_q16);
  LONGS_EQUAL(0, s.ring_fired);
  for (int k = 0; k < 3000; ++k) (void)watch_ringing(c, s, k % 2 != 0 ? 1.4_q16 : -1.4_q16, 15_q16);
  LONGS_EQUAL(0, s.ring_fired);
  LONGS_EQUAL(q16::one().raw(), s.gain_scale.raw());
  c.ring_limit = 0;
  for (int k = 0; k < 100; ++k) (void)watch_ringing(c, s, k % 2 != 0 ? 8_q16 : -8_q16, 15_q16);
  LONGS_EQUAL(0, s.ring_fired);
}
