// Fixed-point controller (firmware) against its double-precision reference
// (host-tools/lib/reference/fuzzy_pid_ref) in closed loop with the §4.2 plant, 12,000 cycles
// (48 s at 4 ms): set-point steps up and down, a ramp, surface steps (blade profile errors) that
// throw the error far beyond FC1's domain, and a sinusoidal reference. The speed gain loop limits
// every cycle's correction, so saturation and anti-windup are exercised too.
//
// Two comparisons:
//   * same inputs: the reference sees exactly the forces the fixed-point loop measured (so any
//     difference is arithmetic: Q15.16 gains and products, Q1.30 memberships, Q16.48 integral);
//   * independent loops: each controller closes its own plant; bounds how far the fixed-point
//     arithmetic moves the force the blade actually sees.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "firmware/control/defaults.hpp"
#include "host-tools/lib/plant/force_loop_plant.hpp"
#include "host-tools/lib/reference/fuzzy_pid_ref.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using fx::q16;

namespace {

constexpr int kCycles = 12000;

// Reference force (N) and surface position (mm) of cycle k.
double f_ref_at(int k) {
  if (k < 2000) return 15;
  if (k < 4000) return 25;
  if (k < 6000) return 5;
  if (k < 8000) return 5 + 25.0 * (k - 6000) / 2000;
  if (k < 10000) return 20;
  return 15 + 12 * std::sin(2 * M_PI * (k - 10000) / 150.0);  // 0.6 s period: FC1 cannot keep up
}
double surface_at(int k) {
  if (k >= 8000 && k < 10000) return ((k - 8000) / 100) % 2 ? 10.0 : 0.0;  // 10 mm steps: 15 N jumps
  return 0;
}

struct Maxima {
  double u = 0, kp = 0, ki = 0, kd = 0, i = 0, force = 0;
  int fc2_cycles = 0, saturated_cycles = 0, fc2_mismatch = 0;
};

Maxima compare(const control::FuzzyPidConfig& cfg, bool independent) {
  const auto sg = control::default_speed_gain_config();
  const auto rcfg = reference::to_reference(cfg);
  const auto rsg = reference::to_reference(sg);
  plant::ForceLoopParams pp;
  pp.cycle_s = cfg.tc_us * 1e-6;
  plant::ForceLoopPlant pf(pp), pd(pp);
  control::FuzzyPidState sf{};
  reference::FuzzyPidRefState sd{};
  Maxima m;
  double ff = pf.measured_force(), fd = pd.measured_force();
  for (int k = 0; k < kCycles; ++k) {
    pf.set_surface(surface_at(k));
    pd.set_surface(surface_at(k));
    const q16 fref = q16::from_double(f_ref_at(k)), fmeas = q16::from_double(ff);
    const auto of = control::update(cfg, sf, fref, fmeas, control::correction_limit(sg, fref - fmeas));
    // Same inputs: the reference sees the fixed loop's (quantized) forces; independent: its own plant.
    const double rr = fref.to_double(), rm = independent ? fd : fmeas.to_double();
    const auto od = reference::update(rcfg, sd, rr, rm, reference::correction_limit(rsg, rr - rm));
    m.u = std::max(m.u, std::fabs(of.u.to_double() - od.u));
    m.kp = std::max(m.kp, std::fabs(of.gains.kp.to_double() - od.kp));
    m.ki = std::max(m.ki, std::fabs(of.gains.ki.to_double() - od.ki));
    m.kd = std::max(m.kd, std::fabs(of.gains.kd.to_double() - od.kd));
    m.i = std::max(m.i, std::fabs(of.i_term.to_double() - od.i_term));
    m.fc2_cycles += of.fc2_on;
    m.saturated_cycles += of.saturated;
    m.fc2_mismatch += of.fc2_on != od.fc2_on;
    ff = pf.step(of.u.to_double());
    fd = independent ? pd.step(od.u) : ff;
    m.force = std::max(m.force, std::fabs(ff - fd));
  }
  return m;
}

void print(const char* what, const Maxima& m) {
  std::printf("\n  fixed vs double, %s, %d cycles: max|du| %.3g mm, max|dKp| %.3g, max|dKi| %.3g, max|dKd| %.3g, "
              "max|dI| %.3g mm, max|dF| %.3g N; FC2 on %d cycles, saturated %d, FC2 switch mismatches %d\n",
              what, kCycles, m.u, m.kp, m.ki, m.kd, m.i, m.force, m.fc2_cycles, m.saturated_cycles, m.fc2_mismatch);
}

}  // namespace

TEST_GROUP(ControllerFixedVsDouble){};

// Independent loops: the plant integrates the correction and the contact is stiff (15 N/mm: one
// Q15.16 LSB of correction, 1.5e-5 mm, is 2.3e-4 N), and the loop has discontinuous decisions (speed
// gain clamp, conditional integration, FC2 hysteresis), so a one-LSB difference at a clamp edge
// shifts a transient by a few such steps. Measured: max |dF| 0.029 N during the 15 N surface steps,
// i.e. 0.2 % of the step; asserted with 2x margin.
// Error budget (same inputs): memberships carry <= 1e-7 relative error, each of the three lerps
// of an inference rounds once (<= 1.6 LSB measured over the whole domain in fuzzy_test), eq. 15 adds
// a product and a sum (gains within 4 LSB = 6.1e-5), P = Kp e multiplies the gain error by |e|
// (<= ~30 N here, but such errors saturate at the speed gain limit), I in Q16.48 is essentially exact.
TEST(ControllerFixedVsDouble, SameInputs) {
  const auto m = compare(control::default_fuzzy_pid_config(), false);
  print("same inputs", m);
  CHECK(m.fc2_cycles > 200);        // the run does exercise FC2 ...
  CHECK(m.saturated_cycles > 200);  // ... and the output clamp / anti-windup
  LONGS_EQUAL(0, m.fc2_mismatch);
  CHECK(m.kp <= 4.0 / 65536);
  CHECK(m.ki <= 4.0 / 65536);
  CHECK(m.kd <= 4.0 / 65536);
  CHECK(m.i <= 1e-4);  // measured 2.2e-5 (controller units)
  CHECK(m.u <= 1e-4);  // measured 2.5e-5 mm
}

TEST(ControllerFixedVsDouble, IndependentLoops) {
  const auto m = compare(control::default_fuzzy_pid_config(), true);
  print("independent loops", m);
  CHECK(m.fc2_cycles > 200);
  CHECK(m.force <= 0.06);
  CHECK(m.u <= 2e-3);
}

TEST(ControllerFixedVsDouble, Fc1OnlyAndFixedGainAt12ms) {
  auto fc1 = control::default_fuzzy_pid_config();
  fc1.mode = control::TuningMode::Fc1;
  fc1.tc_us = 12000;
  const auto m1 = compare(fc1, true);
  print("FC1 only, 12 ms, independent loops", m1);
  CHECK(m1.force <= 0.06);
  const auto m2 = compare(control::fixed_gain_config(fx::q16::lit(0.1), fx::q16::lit(0.2), fx::q16::lit(0.15)), true);
  print("PID B, independent loops", m2);
  CHECK(m2.force <= 0.06);
}
