// The cell step in closed loop with the §4.2 force-loop plant (host-tools/lib/plant), no HAL:
// approach from a gap, contact, the F_ref ramp, steady grinding over a wavy surface, a retract,
// and faults. Prints the force error band it measures (the paper's Fig. 10 figure of merit).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "firmware/app/cell_config_check.hpp"
#include "firmware/app/cell_loop.hpp"
#include "firmware/control/defaults.hpp"
#include "host-tools/lib/plant/force_loop_plant.hpp"

#ifndef AMP  // the disturbance of the wavy-surface test (override with -D to explore)
#define AMP 0.2
#define FREQ 2.0
#define STEP 0.1
#endif
#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::app;

namespace {

struct Band {
  double min = 1e9, max = -1e9, sum_sq = 0;
  int n = 0;
  void add(double e) {
    min = std::min(min, e);
    max = std::max(max, e);
    sum_sq += e * e;
    ++n;
  }
  double rms() const { return n ? std::sqrt(sum_sq / n) : 0; }
};

// Cell + plant. The belt frame is the base frame (R1 = identity), Z_T out of the belt: the plant's
// "into the belt" coordinate is -Z. The plant's contact stiffness is the one the configuration
// was checked against (contact_stiffness_n_per_mm), the plant's other parameters its defaults.
plant::ForceLoopParams rig_plant(const CellConfig& c) {
  plant::ForceLoopParams p;
  p.stiffness = c.contact_stiffness_n_per_mm.to_double();
  p.cycle_s = c.cycle_us * 1e-6;
  return p;
}

struct Rig {
  CellConfig cfg = default_cell_config();
  CellModel model{};
  CellLoopState st{};
  plant::ForceLoopPlant plant{rig_plant(cfg)};
  CellOutputs last{};
  double t = 0;
  std::function<double(double)> surface = [](double) { return 1.0; };  // mm ahead of the start

  void start() {
    CHECK(validate(cfg) == Fault::None);
    plant = plant::ForceLoopPlant{rig_plant(cfg)};
    model = prepare(cfg);
    init(cfg, st);
    plant.set_surface(surface(0));
    plant.reset(0.0);
  }
  CellOutputs cycle(const Command& cmd = {}) {
    CellInputs in;
    in.force.belt[2] = q16::from_double(plant.measured_force());
    in.force.health = {true, 1000, 0, false};
    in.command = cmd;
    last = step(cfg, model, st, in);
    plant.set_surface(surface(t));
    plant.step(-last.rkorr.z.to_double());
    t += cfg.cycle_us * 1e-6;
    return last;
  }
  // Runs until pred or max cycles; returns cycles run.
  int run_until(const std::function<bool()>& pred, int max_cycles) {
    int n = 0;
    while (!pred() && n < max_cycles) {
      cycle();
      ++n;
    }
    return n;
  }
};

}  // namespace

TEST_GROUP(CellPlant){};

TEST(CellPlant, ApproachContactRampAndSteadyForceOnAFlatBelt) {
  Rig r;
  r.start();
  r.cycle({CommandKind::Enable, q16::one()});
  r.cycle({CommandKind::Approach, {}});
  const int to_contact = r.run_until([&] { return r.last.state == CellState::Force; }, 2000);
  CHECK(r.last.state == CellState::Force);
  // 1 mm gap + the threshold's compression at approach_speed, plus the plant's lags (a few cycles).
  const double gap_mm = 1.0 + r.cfg.contact_threshold_n.to_double() / r.cfg.contact_stiffness_n_per_mm.to_double();
  const double per_cycle = r.cfg.approach_speed_mm_s.to_double() * r.cfg.cycle_us * 1e-6;
  CHECK(to_contact >= gap_mm / per_cycle - 1 && to_contact < gap_mm / per_cycle + 10);
  // The ramp: 15 N at 20 N/s from ~2 N is ~0.65 s; then 1 s more to settle.
  for (int i = 0; i < 250 * 2; ++i) r.cycle();
  Band b;
  for (int i = 0; i < 250 * 2; ++i) {
    r.cycle();
    b.add(r.plant.true_force() - 15.0);
  }
  std::printf("\n[cell_plant] flat belt, F_ref 15 N, 2 s steady: error %.4f..%.4f N, rms %.4f N (contact after %d cycles)\n",
              b.min, b.max, b.rms(), to_contact);
  CHECK(r.last.state == CellState::Force);
  CHECK(b.max < 0.1 && b.min > -0.1);
  CHECK(r.st.faults.latched() == Fault::None);
}

TEST(CellPlant, WavySurfaceStaysInsideTwoNewtonsAndDualIsNoWorseThanFixedGain) {
  // Blade profile error: 0.2 mm amplitude at 2 Hz (a 25 mm/s feed over a 12.5 mm wave) plus a
  // 0.1 mm step (an edge) at t = 3 s. Both controllers run the same cell and the same plant.
  // Asserted: both inside the paper's +-2 N, dual no worse in rms. (Measured with the retuned
  // Table 1, 0.1 mm output unit: dual rms ~0.18 N vs fixed ~0.69 N, but dual's single worst peak,
  // at the 0.1 mm edge, is a little higher than fixed's; the printout gives both.)
  const auto run = [](bool dual, Band& band) {
    Rig r;
    if (!dual) r.cfg.pid = control::fixed_gain_config(r.cfg.pid.base.kp, r.cfg.pid.base.ki, r.cfg.pid.base.kd);
    r.surface = [](double t) { return 1.0 + (t > 1.5 ? AMP * std::sin(2 * M_PI * FREQ * (t - 1.5)) : 0.0) + (t > 3.0 ? -STEP : 0.0); };
    r.start();
    r.cycle({CommandKind::Enable, q16::one()});
    r.cycle({CommandKind::Approach, {}});
    r.run_until([&] { return r.last.state == CellState::Force; }, 2000);
    while (r.t < 1.5) r.cycle();
    while (r.t < 5.5) {
      r.cycle();
      band.add(r.plant.true_force() - 15.0);
    }
    CHECK(r.last.state == CellState::Force);
    return r.st.faults.latched();
  };
  Band dual, fixed;
  CHECK(run(true, dual) == Fault::None);
  CHECK(run(false, fixed) == Fault::None);
  std::printf("\n[cell_plant] wavy surface %.1f mm @ %.1f Hz + %.1f mm step, F_ref 15 N, 4 s:\n"
              "  dual fuzzy PID: error %.3f..%.3f N, rms %.3f N\n"
              "  fixed-gain PID: error %.3f..%.3f N, rms %.3f N\n",
              AMP, FREQ, STEP, dual.min, dual.max, dual.rms(), fixed.min, fixed.max, fixed.rms());
  CHECK(dual.rms() <= fixed.rms());
  CHECK(dual.max < 2.0 && dual.min > -2.0);  // the paper's +-2 N accuracy
  CHECK(fixed.max < 2.0 && fixed.min > -2.0);
}

TEST(CellPlant, RetractLeavesTheBeltAndReturnsToIdle) {
  Rig r;
  r.start();
  r.cycle({CommandKind::Enable, q16::one()});
  r.cycle({CommandKind::Approach, {}});
  r.run_until([&] { return r.last.state == CellState::Force; }, 2000);
  for (int i = 0; i < 500; ++i) r.cycle();
  r.cycle({CommandKind::Retract, {}});
  const int n = r.run_until([&] { return r.last.state == CellState::Idle; }, 2000);
  CHECK(r.last.state == CellState::Idle);
  CHECK(r.plant.true_force() == 0.0);
  // Backed off the clear distance from where the force fell below the clear force.
  const double clear_compression = r.cfg.retract_clear_force_n.to_double() / r.cfg.contact_stiffness_n_per_mm.to_double();
  CHECK(r.plant.position() < r.surface(r.t) + clear_compression - r.cfg.retract_clear_distance_mm.to_double() + 0.05);
  std::printf("\n[cell_plant] retract from 15 N to clear: %d cycles (%.0f ms)\n", n, n * 4.0);
}

TEST(CellPlant, SuddenForceAboveLimitRetractsOffTheBelt) {
  Rig r;
  r.start();
  r.cycle({CommandKind::Enable, q16::one()});
  r.cycle({CommandKind::Approach, {}});
  r.run_until([&] { return r.last.state == CellState::Force; }, 2000);
  for (int i = 0; i < 500; ++i) r.cycle();
  r.surface = [](double) { return -25.0; };  // a 26 mm bump: force jumps far above 40 N
  r.run_until([&] { return r.last.state == CellState::Fault; }, 100);
  CHECK(r.st.faults.latched() == Fault::ForceAboveLimit);
  CHECK(r.last.rkorr.z > q16::zero());  // away from the belt
  // The bump is deeper than the 5 mm envelope: the retract ends at the envelope and stops RSI.
  r.run_until([&] { return r.last.stop; }, 2000);
  CHECK(r.last.stop);
  CHECK(r.st.limiter.total.z == r.cfg.max_total_mm);
}

TEST(CellPlant, TwelveMillisecondIpoCycleAlsoSettles) {
  Rig r;
  r.cfg.cycle_us = r.cfg.pid.tc_us = r.cfg.speed_gain.tc_us = 12000;  // RSI_ON(#IPO)
  // The default tables keep 14 % of delay-aware margin at 12 ms (docs/controller.md): the cell
  // must be told to accept that.
  r.cfg.stability_margin = fx::q16::from_raw(6554);
  r.start();
  plant::ForceLoopParams p = rig_plant(r.cfg);
  p.t_s = 0.012;  // the robot's position loop at the IPO rate
  r.plant = plant::ForceLoopPlant{p};
  r.plant.set_surface(1.0);
  r.plant.reset(0.0);
  r.cycle({CommandKind::Enable, q16::one()});
  r.cycle({CommandKind::Approach, {}});
  r.run_until([&] { return r.last.state == CellState::Force; }, 1000);
  CHECK(r.last.state == CellState::Force);
  for (int i = 0; i < 250; ++i) r.cycle();  // 3 s
  Band b;
  for (int i = 0; i < 84; ++i) {
    r.cycle();
    b.add(r.plant.true_force() - 15.0);
  }
  std::printf("\n[cell_plant] 12 ms cycle, flat belt, 1 s steady: error %.4f..%.4f N, rms %.4f N\n", b.min, b.max, b.rms());
  CHECK(b.max < 0.2 && b.min > -0.2);
  CHECK(r.st.faults.latched() == Fault::None);
}

// Repeated passes over the same blade (control.pass_learning): a 0.1 mm, 8 Hz deviation along the
// pass, the same every pass from first contact on. The learned feedforward cuts the error of the
// later passes; cmd.forget_path (a new blade) brings back the first pass's error; a fault in FORCE
// forgets too. Off, the passes are alike.
TEST(CellPlant, LearnedFeedforwardCutsTheErrorOfARepeatedPass) {
  for (const bool on : {false, true}) {
    Rig r;
    r.cfg.pass_learning.enabled = on;
    double t_contact = 1e9;
    r.surface = [&](double t) {
      constexpr double kPi = 3.14159265358979323846;
      return t < t_contact ? 1.0 : 1.0 + 0.1 * std::sin(2 * kPi * 8.0 * (t - t_contact));
    };
    r.start();
    r.cycle({CommandKind::Enable, q16::one()});
    const auto pass = [&] {
      r.cycle({CommandKind::Approach, {}});
      r.run_until([&] { return r.last.state == CellState::Force; }, 2000);
      CHECK(r.last.state == CellState::Force);
      t_contact = r.t;
      for (int i = 0; i < 375; ++i) r.cycle();  // the ramp and 0.8 s more
      Band b;
      for (int i = 0; i < 375; ++i) {
        r.cycle();
        b.add(r.plant.true_force() - 15.0);
      }
      r.cycle({CommandKind::Retract, {}});
      r.run_until([&] { return r.last.state == CellState::Idle; }, 2000);
      CHECK(r.last.state == CellState::Idle);
      t_contact = 1e9;
      return b.rms();
    };
    double rms[6];
    for (int k = 0; k < 4; ++k) rms[k] = pass();
    CHECK(r.cycle({CommandKind::ForgetPath, {}}).command_accepted);
    LONGS_EQUAL(0, r.st.learn.passes);
    rms[4] = pass();
    rms[5] = pass();
    std::printf("\n[cell_plant] learning %s, 8 Hz 0.1 mm deviation, RMS per pass: %.3f %.3f %.3f %.3f | forget | %.3f %.3f N\n",
                on ? "on" : "off", rms[0], rms[1], rms[2], rms[3], rms[4], rms[5]);
    if (!on) {
      for (int k = 2; k < 6; ++k) DOUBLES_EQUAL(rms[1], rms[k], 0.05 * rms[1]);  // (the first starts from the gap)
      LONGS_EQUAL(0, r.st.learn.passes);
      continue;
    }
    CHECK(rms[0] > 0.5);                 // the feedback alone: an 8 Hz wave is beyond it
    CHECK(rms[3] < 0.5 * rms[0]);        // three passes learnt
    DOUBLES_EQUAL(rms[0], rms[4], 0.05 * rms[0]);  // forgotten: the first pass again
    CHECK(rms[5] < 0.85 * rms[4]);
    LONGS_EQUAL(2, r.st.learn.passes);
    // A fault in FORCE discards it all.
    r.cycle({CommandKind::Approach, {}});
    r.run_until([&] { return r.last.state == CellState::Force; }, 2000);
    r.st.faults.raise(Fault::SensorTimeout);
    r.cycle();
    CHECK(r.last.state == CellState::Fault);
    LONGS_EQUAL(0, r.st.learn.passes);
  }
}
