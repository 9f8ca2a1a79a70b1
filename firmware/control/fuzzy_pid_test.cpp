// The dual fuzzy PID update (fuzzy_pid.hpp): PID arithmetic, derivative on the measurement,
// output clamp and conditional-integration anti-windup, bumpless gain changes, reset/set_integral,
// the FC2 switch hysteresis and eq. 15's gain composition. Mechanism tests use a fixed-gain
// configuration with round numbers; fuzzy tests read every threshold and table from the
// configuration under test, so retuning the defaults cannot break them.
#include <cstdint>
#include <utility>

#include "firmware/control/defaults.hpp"
#include "firmware/control/fuzzy_pid.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::control;
using namespace bf::fx::literals;
using bf::fx::q16;

namespace {

constexpr double kLsb = 1.0 / 65536.0;

// Kp 0.5, Ki 2, Kd 0.25, tc 4 ms, generous limits: Ki*tc*e = 0.008 mm per cycle per N. One output
// unit = 1 mm so the arithmetic reads directly in mm (OutputUnitScalesTheSum tests the unit).
FuzzyPidConfig round_pid() {
  FuzzyPidConfig c = fixed_gain_config(0.5_q16, 2_q16, 0.25_q16);
  c.tc_us = 4000;
  c.i_limit = 100_q16;
  c.output_unit_mm = q16::one();
  return c;
}

const q16 kBig = 1000_q16;  // u_limit that never clamps

// The same without D, for tests that jump the error and look at P and I alone.
FuzzyPidConfig round_pi() {
  FuzzyPidConfig c = round_pid();
  c.base.kd = c.gain_min.kd = c.gain_max.kd = q16::zero();
  return c;
}

// One cycle with the error given directly: f_ref = 50 N, f_meas = 50 - e.
FuzzyPidOutput step_e(const FuzzyPidConfig& c, FuzzyPidState& s, q16 e, q16 lim = kBig) {
  return update(c, s, 50_q16, 50_q16 - e, lim);
}

}  // namespace

TEST_GROUP(FuzzyPid){};

TEST(FuzzyPid, FirstCycleHasNoEcAndNoDerivative) {
  const FuzzyPidConfig c = round_pid();
  FuzzyPidState s{};
  const auto o = update(c, s, 20_q16, 3_q16, kBig);
  LONGS_EQUAL(0, o.ec.raw());
  LONGS_EQUAL(0, o.d_term.raw());
  LONGS_EQUAL((17_q16).raw(), o.e.raw());
  CHECK(s.primed);
}

TEST(FuzzyPid, ProportionalIntegralDerivativeArithmetic) {
  const FuzzyPidConfig c = round_pid();
  FuzzyPidState s{};
  for (int k = 1; k <= 100; ++k) {
    const auto o = step_e(c, s, 1_q16);
    DOUBLES_EQUAL(0.5, o.p_term.to_double(), 0.0);
    DOUBLES_EQUAL(0.008 * k, o.i_term.to_double(), 1.0 * kLsb);  // Q48 integral: one rounding on output
    DOUBLES_EQUAL(o.p_term.to_double() + o.i_term.to_double() + o.d_term.to_double(), o.u.to_double(), 1.5 * kLsb);
    LONGS_EQUAL(0, o.d_term.raw());
  }
  // A measured force rising by 2 N gives d = -2 N, d_term = -0.5 mm.
  const auto o = update(c, s, 50_q16, 51_q16, kBig);
  DOUBLES_EQUAL(-0.5, o.d_term.to_double(), 0.0);
  DOUBLES_EQUAL(-2.0, o.ec.to_double(), 0.0);
  // At 12 ms the same error integrates three times faster.
  FuzzyPidConfig c12 = c;
  c12.tc_us = 12000;
  FuzzyPidState s12{};
  DOUBLES_EQUAL(0.024, step_e(c12, s12, 1_q16).i_term.to_double(), kLsb);
}

TEST(FuzzyPid, NoDerivativeKickOnSetpointStep) {
  const FuzzyPidConfig c = round_pid();
  FuzzyPidState s{};
  update(c, s, 10_q16, 10_q16, kBig);
  const auto o = update(c, s, 20_q16, 10_q16, kBig);  // reference steps by 10 N, force unchanged
  LONGS_EQUAL(0, o.d_term.raw());
  DOUBLES_EQUAL(10.0, o.ec.to_double(), 0.0);  // ec does see the step (it schedules FC1/FC2)
  DOUBLES_EQUAL(5.0 + 0.08, o.u.to_double(), 2 * kLsb);
  // The same error change caused by the force does act on D.
  FuzzyPidState s2{};
  update(c, s2, 20_q16, 20_q16, kBig);
  DOUBLES_EQUAL(-2.5, update(c, s2, 20_q16, 30_q16, kBig).d_term.to_double(), 0.0);
}

TEST(FuzzyPid, OutputIsClampedToTheCycleLimit) {
  const FuzzyPidConfig c = round_pi();
  FuzzyPidState s{};
  const q16 lim = 0.1_q16;
  auto o = step_e(c, s, 5_q16, lim);
  LONGS_EQUAL(lim.raw(), o.u.raw());
  CHECK(o.saturated);
  o = step_e(c, s, -5_q16, lim);
  LONGS_EQUAL((-lim).raw(), o.u.raw());
  CHECK(o.saturated);
  o = step_e(c, s, -5_q16, -lim);  // the sign of the limit is ignored
  LONGS_EQUAL((-lim).raw(), o.u.raw());
  o = step_e(c, s, 0.01_q16, lim);
  CHECK_FALSE(o.saturated);
  FuzzyPidState z{};
  LONGS_EQUAL(0, step_e(c, z, 3_q16, q16::zero()).u.raw());  // zero limit: no motion at all
  // Extreme inputs saturate e instead of wrapping, and the output stays at the limit.
  FuzzyPidState x{};
  o = update(c, x, q16::max(), q16::min(), lim);
  LONGS_EQUAL(q16::max().raw(), o.e.raw());
  LONGS_EQUAL(lim.raw(), o.u.raw());
  o = update(c, x, q16::min(), q16::max(), lim);
  LONGS_EQUAL(q16::min().raw(), o.e.raw());
  LONGS_EQUAL((-lim).raw(), o.u.raw());
}

TEST(FuzzyPid, AntiWindupFreezesTheIntegralWhileClamped) {
  const FuzzyPidConfig c = round_pi();
  FuzzyPidState s{};
  const q16 lim = 0.1_q16;
  for (int k = 0; k < 200; ++k) {
    const auto o = step_e(c, s, 1_q16, lim);  // P alone (0.5) exceeds the limit
    CHECK(o.saturated);
    LONGS_EQUAL(0, o.i_term.raw());
  }
  // Leaving saturation there is no wound-up integral to unwind: the first unclamped cycle is P + one step of I.
  const auto o = step_e(c, s, 0.1_q16, lim);
  CHECK_FALSE(o.saturated);
  DOUBLES_EQUAL(0.05 + 0.0008, o.u.to_double(), 2 * kLsb);
  // Negative side.
  FuzzyPidState n{};
  for (int k = 0; k < 50; ++k) LONGS_EQUAL(0, step_e(c, n, -1_q16, lim).i_term.raw());
}

TEST(FuzzyPid, IntegralMayShrinkWhileClamped) {
  // Clamped high by a large integral while the error is negative: integrating pulls out of the clamp, so it runs.
  FuzzyPidConfig c = round_pid();
  c.base.kp = c.gain_max.kp = 0.001_q16;
  FuzzyPidState s{};
  set_integral(s, 5_q16);
  const auto o = step_e(c, s, -1_q16, 0.01_q16);
  CHECK(o.saturated);
  LONGS_EQUAL((0.01_q16).raw(), o.u.raw());
  DOUBLES_EQUAL(5.0 - 0.008, o.i_term.to_double(), kLsb);
}

TEST(FuzzyPid, IntegralIsClampedToItsLimit) {
  FuzzyPidConfig c = round_pid();
  c.i_limit = 0.05_q16;
  FuzzyPidState s{};
  FuzzyPidOutput o{};
  for (int k = 0; k < 100; ++k) o = step_e(c, s, 1_q16);
  LONGS_EQUAL(c.i_limit.raw(), o.i_term.raw());
  for (int k = 0; k < 200; ++k) o = step_e(c, s, -1_q16);
  LONGS_EQUAL((-c.i_limit).raw(), o.i_term.raw());
  FuzzyPidConfig none = c;
  none.i_limit = q16::zero();
  FuzzyPidState s0{};
  LONGS_EQUAL(0, step_e(none, s0, 3_q16).i_term.raw());
}

TEST(FuzzyPid, BumplessWhenGainsChange) {
  // Integrating Ki*e (not storing sum(e)) means a new Ki acts on future errors only: at e = 0 and a
  // steady force the output does not move at all when every gain, even the mode, changes.
  FuzzyPidConfig a = round_pid();
  FuzzyPidState s{};
  for (int k = 0; k < 50; ++k) step_e(a, s, 1_q16);
  step_e(a, s, q16::zero());  // the force moved by 1 N: this cycle has a D term
  auto o = step_e(a, s, q16::zero());
  const q16 u_before = o.u;
  o = step_e(a, s, q16::zero());
  LONGS_EQUAL(u_before.raw(), o.u.raw());
  FuzzyPidConfig b = fixed_gain_config(0.9_q16, 0.1_q16, 0.6_q16);
  b.i_limit = a.i_limit;
  b.output_unit_mm = a.output_unit_mm;  // (a different output unit is a different controller, not a gain change)
  LONGS_EQUAL(u_before.raw(), step_e(b, s, q16::zero()).u.raw());
  FuzzyPidConfig d = default_fuzzy_pid_config();
  d.i_limit = a.i_limit;
  d.output_unit_mm = a.output_unit_mm;
  LONGS_EQUAL(u_before.raw(), step_e(d, s, q16::zero()).u.raw());
  // With an error present, doubling Ki after 50 cycles adds one new increment Ki_new * tc * e = 0.016 mm,
  // not the jump (Ki_new - Ki_old) * tc * sum(e) = 0.4 mm of the textbook Ki * sum(e) form.
  FuzzyPidConfig k1 = a;
  k1.base = k1.gain_min = k1.gain_max = {0_q16, 2_q16, 0_q16};
  FuzzyPidConfig k2 = k1;
  k2.base = k2.gain_min = k2.gain_max = {0_q16, 4_q16, 0_q16};
  FuzzyPidState t{};
  FuzzyPidOutput prev{};
  for (int k = 0; k < 50; ++k) prev = step_e(k1, t, 1_q16);
  const auto next = step_e(k2, t, 1_q16);
  DOUBLES_EQUAL(0.016, next.u.to_double() - prev.u.to_double(), 2 * kLsb);
}

// u = (P + I + D) * output_unit_mm, clamped in mm; the terms stay in controller units.
TEST(FuzzyPid, OutputUnitScalesTheSum) {
  FuzzyPidConfig c = round_pid();
  c.output_unit_mm = 0.1_q16;
  FuzzyPidState s{};
  auto o = step_e(c, s, 1_q16);
  DOUBLES_EQUAL(0.5, o.p_term.to_double(), 0.0);
  DOUBLES_EQUAL(0.1 * (0.5 + 0.008), o.u.to_double(), 1.5 * kLsb);
  o = step_e(c, s, 10_q16, 0.3_q16);  // sum 5.0 + I + D (units) = 0.5.. mm > 0.3 mm
  CHECK(o.saturated);
  LONGS_EQUAL((0.3_q16).raw(), o.u.raw());
  o = step_e(c, s, 4_q16, 1_q16);  // D = -0.25 * 6 = -1.5, P = 2, I ~ 0.016: sum ~ 0.52 units = 0.052 mm
  CHECK_FALSE(o.saturated);
  DOUBLES_EQUAL(0.1 * (o.p_term.to_double() + o.i_term.to_double() + o.d_term.to_double()), o.u.to_double(), 2 * kLsb);
  // set_integral is in controller units too.
  FuzzyPidState t{};
  set_integral(t, 0.5_q16);
  DOUBLES_EQUAL(0.05, step_e(c, t, q16::zero()).u.to_double(), kLsb);
}

TEST(FuzzyPid, ResetAndSetIntegral) {
  const FuzzyPidConfig c = round_pid();
  FuzzyPidState s{};
  for (int k = 0; k < 20; ++k) step_e(c, s, 7_q16);
  reset(s);
  CHECK_FALSE(s.primed);
  CHECK_FALSE(s.fc2_on);
  LONGS_EQUAL(0, static_cast<long>(s.i_q48));
  LONGS_EQUAL(0, step_e(c, s, q16::zero()).u.raw());
  // Taking over an existing output: set_integral(x) then e = 0, no force change -> u == x exactly.
  for (q16 x : {0.0375_q16, -0.02_q16, q16::zero()}) {
    FuzzyPidState t{};
    set_integral(t, x);
    const auto o = step_e(c, t, q16::zero());
    LONGS_EQUAL(x.raw(), o.u.raw());
    LONGS_EQUAL(x.raw(), o.i_term.raw());
  }
}

TEST(FuzzyPid, FixedGainModeUsesTheBaseGains) {
  const FuzzyPidConfig c = round_pid();
  FuzzyPidState s{};
  for (q16 e : {0_q16, 3_q16, -20_q16, 7_q16}) {
    const auto o = step_e(c, s, e);
    CHECK(o.gains.kp == c.base.kp && o.gains.ki == c.base.ki && o.gains.kd == c.base.kd);
    LONGS_EQUAL(0, o.dkp.raw());
    CHECK_FALSE(o.fc2_on);
    LONGS_EQUAL(q16::one().raw(), o.lambda_p.raw());
  }
}

TEST(FuzzyPid, GainsComposeAsEq15AndStayInTheirRanges) {
  const FuzzyPidConfig c = default_fuzzy_pid_config();
  FuzzyPidState s{};
  std::uint32_t x = 1;
  int on = 0, off = 0;
  for (int k = 0; k < 5000; ++k) {
    x = x * 1664525u + 1013904223u;
    // Errors up to +-32 N (inside and beyond both FC1's and FC2's domains), every other one within
    // +-2 N (where FC2's switch, on at 1.5 N, also turns off).
    const q16 e = q16::from_raw((static_cast<std::int32_t>(x >> 10) - (1 << 21)) >> ((k & 1) != 0 ? 4 : 0));
    const auto o = step_e(c, s, e);
    const Membership m1e = fuzzify(c.fc1_e, o.e), m1c = fuzzify(c.fc1_ec, o.ec);
    LONGS_EQUAL(infer(c.dkp, m1e, m1c).raw(), o.dkp.raw());
    LONGS_EQUAL(infer(c.dki, m1e, m1c).raw(), o.dki.raw());
    LONGS_EQUAL(infer(c.dkd, m1e, m1c).raw(), o.dkd.raw());
    if (o.fc2_on) {
      ++on;
      const Membership m2e = fuzzify(c.fc2_e, o.e), m2c = fuzzify(c.fc2_ec, o.ec);
      LONGS_EQUAL(infer(c.lambda_p, m2e, m2c).raw(), o.lambda_p.raw());
      LONGS_EQUAL(infer(c.lambda_d, m2e, m2c).raw(), o.lambda_d.raw());
    } else {
      ++off;
      LONGS_EQUAL(q16::one().raw(), o.lambda_p.raw());  // eq. 14
      LONGS_EQUAL(q16::one().raw(), o.lambda_d.raw());
    }
    LONGS_EQUAL(bf::fx::clamp(c.base.kp + o.lambda_p * o.dkp, c.gain_min.kp, c.gain_max.kp).raw(), o.gains.kp.raw());
    LONGS_EQUAL(bf::fx::clamp(c.base.ki + o.dki, c.gain_min.ki, c.gain_max.ki).raw(), o.gains.ki.raw());
    LONGS_EQUAL(bf::fx::clamp(c.base.kd + o.lambda_d * o.dkd, c.gain_min.kd, c.gain_max.kd).raw(), o.gains.kd.raw());
    LONGS_EQUAL(o.fc2_on, s.fc2_on);
  }
  CHECK(on > 500 && off > 500);  // both branches exercised
}

TEST(FuzzyPid, GainRangesClampTheScheduledGains) {
  FuzzyPidConfig c = default_fuzzy_pid_config();
  c.base = {50_q16, 50_q16, 50_q16};
  FuzzyPidState s{};
  auto o = step_e(c, s, 1_q16);
  CHECK(o.gains.kp == c.gain_max.kp && o.gains.ki == c.gain_max.ki && o.gains.kd == c.gain_max.kd);
  c.base = {-5_q16, -5_q16, -5_q16};
  o = step_e(c, s, 1_q16);
  CHECK(o.gains.kp == c.gain_min.kp && o.gains.ki == c.gain_min.ki && o.gains.kd == c.gain_min.kd);
}

// Eq. 13 with hysteresis: on at |e| >= delta_on, off only once |e| < delta_off, unchanged in between.
TEST(FuzzyPid, Fc2SwitchHysteresis) {
  const FuzzyPidConfig c = default_fuzzy_pid_config();
  CHECK(c.delta_off < c.delta_on);
  const q16 lsb = q16::from_raw(1);
  const q16 mid = q16::from_raw((c.delta_on.raw() + c.delta_off.raw()) / 2);
  struct {
    q16 e;
    bool on;
  } seq[] = {
      {q16::zero(), false},        {c.delta_on - lsb, false}, {mid, false},          {c.delta_on, true},
      {mid, true},                 {c.delta_off, true},       {-mid, true},          {-c.delta_off, true},
      {c.delta_off - lsb, false},  {mid, false},              {-(c.delta_on - lsb), false},
      {-c.delta_on, true},         {q16::from_int(-300), true}, {-(c.delta_off - lsb), false},
      {q16::max(), true},          {q16::zero(), false},
  };
  FuzzyPidState s{};
  for (const auto& st : seq) {
    const auto o = step_e(c, s, st.e);
    LONGS_EQUAL(st.on, o.fc2_on);
    if (!o.fc2_on) {
      LONGS_EQUAL(q16::one().raw(), o.lambda_p.raw());
      LONGS_EQUAL(q16::one().raw(), o.lambda_d.raw());
    }
  }
}

TEST(FuzzyPid, Fc2NeverRunsOutsideDualMode) {
  FuzzyPidConfig c = default_fuzzy_pid_config();
  for (TuningMode m : {TuningMode::Fc1, TuningMode::FixedGain}) {
    c.mode = m;
    FuzzyPidState s{};
    s.fc2_on = true;  // even a stale "on" from a previous mode is dropped
    for (q16 e : {20_q16, -20_q16, c.delta_on, 100_q16}) {
      const auto o = step_e(c, s, e);
      CHECK_FALSE(o.fc2_on);
      LONGS_EQUAL(q16::one().raw(), o.lambda_p.raw());
    }
  }
}

TEST(FuzzyPid, ValidRejectsBrokenConfigs) {
  const FuzzyPidConfig good = default_fuzzy_pid_config();
  CHECK(valid(good));
  CHECK(valid(round_pid()));
  FuzzyPidConfig c = good;
  c.delta_off = c.delta_on;
  CHECK_FALSE(valid(c));
  c = good;
  c.delta_off = -1_q16;
  c.delta_on = 2_q16;
  CHECK_FALSE(valid(c));
  c = good;
  c.gain_min.ki = c.gain_max.ki + q16::from_raw(1);
  CHECK_FALSE(valid(c));
  c = good;
  c.gain_min.kd = c.gain_max.kd + q16::from_raw(1);
  CHECK_FALSE(valid(c));
  c = good;
  c.i_limit = -0.01_q16;
  CHECK_FALSE(valid(c));
  c = good;
  c.tc_us = 0;
  CHECK_FALSE(valid(c));
  c.tc_us = 100001;
  CHECK_FALSE(valid(c));
  c.tc_us = 100000;
  CHECK(valid(c));
  c = good;
  c.output_unit_mm = q16::zero();
  CHECK_FALSE(valid(c));
  c.output_unit_mm = 10_q16 + q16::from_raw(1);
  CHECK_FALSE(valid(c));
  c.output_unit_mm = 10_q16;
  CHECK(valid(c));
  c = good;
  c.mode = static_cast<TuningMode>(3);
  CHECK_FALSE(valid(c));
  c = good;
  c.lambda_d.rules[2][5] = 7;
  CHECK_FALSE(valid(c));
  c = good;
  c.fc2_ec.inv_gap[3] = c.fc2_ec.inv_gap[3] + bf::fx::q30::from_raw(1);  // points and reciprocals disagree
  CHECK_FALSE(valid(c));
  c = good;
  c.fc1_e.points[2] = c.fc1_e.points[4];  // edited without set_points
  CHECK_FALSE(valid(c));
}

// The in-place update writes every field of its output: started from garbage it equals the
// value-returning form, cycle by cycle, in all three modes, through FC2 switching and saturation.
TEST(FuzzyPid, InPlaceUpdateWritesEveryFieldAndEqualsTheReturningForm) {
  for (TuningMode mode : {TuningMode::FixedGain, TuningMode::Fc1, TuningMode::Dual}) {
    FuzzyPidConfig c = default_fuzzy_pid_config();
    c.mode = mode;
    FuzzyPidState a{}, b{};
    std::uint32_t lcg = 5;
    for (int k = 0; k < 600; ++k) {
      lcg = lcg * 1664525u + 1013904223u;
      const q16 f = q16::from_int(k < 200 ? 45 : (k < 400 ? 20 : -5)) + q16::from_raw(static_cast<std::int32_t>(lcg >> 13) - (1 << 18));
      const q16 lim = (k % 7 == 0) ? 0.01_q16 : 0.3_q16;
      const FuzzyPidOutput want = update(c, a, 20_q16, f, lim);
      FuzzyPidOutput got;
      for (q16* v : {&got.u, &got.e, &got.ec, &got.dkp, &got.dki, &got.dkd, &got.lambda_p, &got.lambda_d, &got.gains.kp,
                     &got.gains.ki, &got.gains.kd, &got.p_term, &got.i_term, &got.d_term})
        *v = q16::from_raw(static_cast<std::int32_t>(0x5A5A5A5A ^ k));
      got.fc2_on = (k % 2) == 0;
      got.saturated = (k % 3) == 0;
      update(c, b, 20_q16, f, lim, got);
      for (auto [x, y] : {std::pair{want.u, got.u}, {want.e, got.e}, {want.ec, got.ec}, {want.dkp, got.dkp},
                          {want.dki, got.dki}, {want.dkd, got.dkd}, {want.lambda_p, got.lambda_p},
                          {want.lambda_d, got.lambda_d}, {want.gains.kp, got.gains.kp}, {want.gains.ki, got.gains.ki},
                          {want.gains.kd, got.gains.kd}, {want.p_term, got.p_term}, {want.i_term, got.i_term},
                          {want.d_term, got.d_term}})
        LONGS_EQUAL(x.raw(), y.raw());
      CHECK_EQUAL(want.fc2_on, got.fc2_on);
      CHECK_EQUAL(want.saturated, got.saturated);
      CHECK_EQUAL(a.i_q48, b.i_q48);
    }
  }
}

// Issue part 3 c: where FC2 acts (|e| >= delta_on) the correction limit binds, so FC2's lambda_p
// reaches the robot only by raising that limit: dual corrects faster than FC1 there, equal below.
TEST(FuzzyPid, Fc2RaisesTheBindingCorrectionLimit) {
  const FuzzyPidConfig dual = default_fuzzy_pid_config();
  FuzzyPidConfig fc1 = dual;
  fc1.mode = TuningMode::Fc1;
  const q16 lim = 0.08_q16;
  FuzzyPidState sd{}, s1{};
  (void)update(dual, sd, 15_q16, 15_q16, lim);  // primed at e = 0
  (void)update(fc1, s1, 15_q16, 15_q16, lim);
  const FuzzyPidOutput od = update(dual, sd, 15_q16, 7_q16, lim);  // e = 8 N: an edge cut-in
  const FuzzyPidOutput o1 = update(fc1, s1, 15_q16, 7_q16, lim);
  CHECK(od.fc2_on);
  LONGS_EQUAL(lim.raw(), o1.u.raw());  // FC1: at the limit
  CHECK(lim < od.u);                   // dual: beyond it, by lambda_p
  CHECK(!(lim * od.lambda_p < od.u));
  // Off, the limit is the limit again.
  FuzzyPidConfig plain = dual;
  plain.fc2_scales_limit = false;
  FuzzyPidState sp{};
  (void)update(plain, sp, 15_q16, 15_q16, lim);
  LONGS_EQUAL(lim.raw(), update(plain, sp, 15_q16, 7_q16, lim).u.raw());
}
