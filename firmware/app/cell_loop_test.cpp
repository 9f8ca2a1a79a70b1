#include "firmware/app/cell_loop.hpp"

#include "firmware/app/cell_config_check.hpp"
#include "firmware/control/speed_gain.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::app;
using namespace bf::fx::literals;

namespace {
// A fresh, healthy sample pressing with `f_n` newtons (belt pushes the blade along +Z_T).
ForceSample pressing(q16 f_n) {
  ForceSample s;
  s.belt[2] = f_n;
  s.health = {true, 1000, 0, false};
  return s;
}

// Within 2 LSB: rotations through Q1.30 round once per product.
void check_near(q16 want, q16 got, int lsb = 2) {
  const int d = want.raw() - got.raw();
  CHECK_TEXT(d <= lsb && d >= -lsb, "values differ by more than the rounding allowance");
}
}  // namespace

TEST_GROUP(CellLoop) {
  CellConfig cfg = default_cell_config();
  CellModel model{};
  CellLoopState st{};
  CellInputs in{};

  void setup() override {
    CHECK(validate(cfg) == Fault::None);
    model = prepare(cfg);
    init(cfg, st);
    in.force = pressing(0_q16);
  }
  void rebuild() {
    CHECK(validate(cfg) == Fault::None);
    model = prepare(cfg);
  }
  CellOutputs run(const Command& cmd = {}) {
    in.command = cmd;
    const CellOutputs o = step(cfg, model, st, in);
    in.command = {};
    return o;
  }
  void enter_force() {
    run({CommandKind::Enable, 1_q16});
    CHECK(run({CommandKind::Approach, {}}).state == CellState::Approach);
    in.force = pressing(3_q16);
    CHECK(run().state == CellState::Force);
  }
  // A fresh cell driven into one of the states that correct: 0 APPROACH, 1 FORCE, 2 RETRACT.
  // `session`: the robot's RSI session starts first, as on the machine; `pressing_cycles`: cycles
  // at 10 N in FORCE before a retract (a limiter total and an integral to go stale).
  void enter_correcting(int which, bool session, int pressing_cycles = 0) {
    init(cfg, st);
    if (session) (void)restart_session(st);
    in = CellInputs{};
    in.force = pressing(0_q16);
    if (which == 0) {
      run({CommandKind::Enable, 1_q16});
      run({CommandKind::Approach, {}});
      return;
    }
    enter_force();
    if (pressing_cycles > 0) {
      in.force = pressing(10_q16);
      for (int i = 0; i < pressing_cycles; ++i) run();
    }
    if (which == 2) run({CommandKind::Retract, {}});
  }
};

TEST(CellLoop, IdleSendsNothingAndDoesNotStop) {
  const CellOutputs o = run();
  CHECK(o.state == CellState::Idle);
  CHECK(o.rkorr == Pose6{});
  CHECK(!o.stop && !o.correcting);
}

TEST(CellLoop, ApproachNeedsEnableThenMovesIntoTheBeltAtApproachSpeed) {
  CHECK(!run({CommandKind::Approach, {}}).command_accepted);
  run({CommandKind::Enable, 1_q16});
  const CellOutputs o = run({CommandKind::Approach, {}});
  CHECK(o.state == CellState::Approach);
  // 5 mm/s * 4 ms = 0.02 mm per cycle along -Z_T; R1 = identity: base -Z.
  check_near(-0.02_q16, o.rkorr.z);
  CHECK(o.rkorr.x == q16::zero() && o.rkorr.y == q16::zero());
  CHECK(o.rkorr.a == q16::zero() && o.rkorr.b == q16::zero() && o.rkorr.c == q16::zero());
}

TEST(CellLoop, ContactAboveThresholdEntersForceBumplessly) {
  run({CommandKind::Enable, 1_q16});
  run({CommandKind::Approach, {}});
  in.force = pressing(cfg.contact_threshold_n);  // at the threshold: not yet
  CHECK(run().state == CellState::Approach);
  in.force = pressing(cfg.contact_threshold_n + q16::from_raw(1));
  const CellOutputs o = run();
  CHECK(o.state == CellState::Force);
  CHECK(o.f_ref_now_n <= o.f_normal_n + model.ramp_step_n);  // reference starts at the force found
  CHECK(o.rkorr.z < q16::zero());                              // still pressing in, no stop
}

TEST(CellLoop, ForceReferenceRampsAtConfiguredRate) {
  enter_force();
  in.force = pressing(3_q16);
  q16 prev = run().f_ref_now_n;
  for (int i = 0; i < 20; ++i) {
    const q16 now = run().f_ref_now_n;
    check_near(model.ramp_step_n, now - prev, 0);  // 20 N/s * 4 ms = 0.08 N per cycle
    prev = now;
  }
  // Lower the reference below the present one: it ramps down at the same rate.
  CHECK(run({CommandKind::SetForceRef, 2_q16}).command_accepted);
  const q16 a = run().f_ref_now_n;
  check_near(-model.ramp_step_n, run().f_ref_now_n - a, 0);
}

TEST(CellLoop, ReferenceOutsideWorkingRangeIsRefusedWithFault) {
  const CellOutputs o = run({CommandKind::SetForceRef, 31_q16});
  CHECK(!o.command_accepted);
  CHECK_EQUAL(1u, st.faults.count(Fault::ReferenceOutOfRange));
  CHECK(st.f_ref_target_n == cfg.f_ref_n);
  CHECK(!run({CommandKind::SetForceRef, -1_q16}).command_accepted);
  CHECK(run({CommandKind::SetForceRef, 30_q16}).command_accepted);
  CHECK(st.faults.latched() == Fault::None);
}

TEST(CellLoop, ForceLoopPressesWhenLightAndBacksOffWhenHeavy) {
  enter_force();
  st.f_ref_now_n = 15_q16;  // skip the ramp
  in.force = pressing(10_q16);
  CellOutputs o = run();  // the jump 3 -> 10 N kicks the derivative (on the measurement) once
  o = run();
  CHECK(o.pid.u > q16::zero());
  CHECK(o.rkorr.z < q16::zero());  // -Z_T = into the belt
  CHECK(o.u_limit_mm > q16::zero());
  in.force = pressing(25_q16);
  o = run();
  o = run();
  CHECK(o.rkorr.z > q16::zero());
}

TEST(CellLoop, SpeedGainLimitsTheCorrectionPerCycle) {
  enter_force();
  st.f_ref_now_n = 15_q16;
  in.force = pressing(14_q16);  // |e| = 1 N: lambda_v = 1
  CellOutputs o = run();
  check_near(control::correction_limit(cfg.speed_gain, 1_q16), o.u_limit_mm, 0);
  in.force = pressing(3_q16);  // |e| = 12 N: lambda_v = 3, capped by the per-cycle limit
  o = run();
  // FC2 is on at |e| = 12 N: its lambda_p raises the binding limit (fuzzy_pid.hpp, fc2_scales_limit).
  CHECK(o.pid.fc2_on);
  check_near(fx::min_of(control::correction_limit(cfg.speed_gain, 12_q16), cfg.max_step_mm) * o.pid.lambda_p, o.u_limit_mm, 0);
  CHECK(control::correction_limit(cfg.speed_gain, 1_q16) < o.u_limit_mm);
  // The wire carries 1e-4 mm: the increment may exceed the limit by half of that in rounding.
  CHECK(fx::abs(o.rkorr.z) <= o.u_limit_mm + q16::ratio(1, 20000));
}

TEST(CellLoop, StaleSampleInForceHoldsTheCycle) {
  enter_force();
  in.force.health.age_us = cfg.force_max_age_us + 1;
  const CellOutputs o = run();
  CHECK(o.state == CellState::Force);  // not timed out yet
  CHECK(o.rkorr == Pose6{});
}

TEST(CellLoop, SelectionMatrixPicksTheForceAxisAndZeroesTheOthers) {
  cfg.selection = {1, 0, 0, 0, 0, 0};
  rebuild();
  run({CommandKind::Enable, 1_q16});
  in.force.belt = Wrench6{{7_q16, 0_q16, 9_q16, 1_q16, 1_q16, 1_q16}};  // Z force ignored: X is force-controlled
  in.force.belt[0] = 0_q16;
  const CellOutputs o = run({CommandKind::Approach, {}});
  check_near(-0.02_q16, o.rkorr.x);
  CHECK(o.rkorr.y == q16::zero() && o.rkorr.z == q16::zero());
}

TEST(CellLoop, BaseFrameRotatesByTheBeltFrame) {
  cfg.gravity.belt_abc_deg = {0_q16, 90_q16, 0_q16};  // Ry(90): Z_T = +X_base
  rebuild();
  run({CommandKind::Enable, 1_q16});
  const CellOutputs o = run({CommandKind::Approach, {}});
  check_near(-0.02_q16, o.rkorr.x);
  check_near(0_q16, o.rkorr.y);
  check_near(0_q16, o.rkorr.z);
}

TEST(CellLoop, ToolFrameAlsoUndoesTheToolOrientation) {
  cfg.gravity.belt_abc_deg = {0_q16, 90_q16, 0_q16};  // press direction in base: -X
  cfg.correction_frame = CorrectionFrame::Tool;
  rebuild();
  in.robot_pose.a = 90_q16;  // tool turned 90 deg about Z: base -X is tool +Y
  run({CommandKind::Enable, 1_q16});
  const CellOutputs o = run({CommandKind::Approach, {}});
  check_near(0_q16, o.rkorr.x);
  check_near(0.02_q16, o.rkorr.y);
  check_near(0_q16, o.rkorr.z);
}

TEST(CellLoop, BeltFrameSendsTheBeltVector) {
  cfg.gravity.belt_abc_deg = {30_q16, 20_q16, 10_q16};
  cfg.correction_frame = CorrectionFrame::Belt;
  rebuild();
  run({CommandKind::Enable, 1_q16});
  const CellOutputs o = run({CommandKind::Approach, {}});
  CHECK(o.rkorr.x == q16::zero() && o.rkorr.y == q16::zero());
  check_near(-0.02_q16, o.rkorr.z, 0);
}

TEST(CellLoop, RetractCommandBacksOffUntilClearThenIdle) {
  enter_force();
  CellOutputs o = run({CommandKind::Retract, {}});
  CHECK(o.state == CellState::Retract);
  check_near(0.04_q16, o.rkorr.z);  // 10 mm/s * 4 ms away from the belt
  in.force = pressing(0.5_q16);     // below the clear force
  int cycles = 0;
  while (o.state == CellState::Retract && cycles < 1000) {
    o = run();
    ++cycles;
  }
  CHECK(o.state == CellState::Idle);
  // 2 mm at 0.04 mm per cycle (0.04 is 2621/65536: one more cycle to cover the full 2 mm), plus
  // the cycle that declares it clear.
  const int steps = (cfg.retract_clear_distance_mm.raw() + model.retract_step_mm.raw() - 1) / model.retract_step_mm.raw();
  CHECK_EQUAL(steps + 1, cycles);
  CHECK_EQUAL(51, steps);
  CHECK(!o.stop);
  CHECK(run().rkorr == Pose6{});
}

// Off the belt the compensated force wanders by the identification residual: a sample between
// the clear force (1 N) and the contact threshold (2 N) pauses the clear distance, one of contact
// starts it again.
TEST(CellLoop, RetractClearDistancePausesBetweenClearAndContactAndRestartsOnContact) {
  enter_force();
  CellOutputs o = run({CommandKind::Retract, {}});
  const auto cycles_to_clear = [&](int limit) {
    int n = 0;
    while (o.state == CellState::Retract && n < limit) {
      o = run();
      ++n;
    }
    return n;
  };
  in.force = pressing(0.5_q16);
  int n = cycles_to_clear(30);  // (CHECK_EQUAL evaluates its arguments again on a failure)
  CHECK_EQUAL(30, n);           // 30 of the 52 cycles' distance
  in.force = pressing(1.5_q16);  // between: paused, not cleared, not restarted
  n = cycles_to_clear(40);
  CHECK_EQUAL(40, n);
  CHECK(o.state == CellState::Retract);
  in.force = pressing(0.5_q16);
  n = cycles_to_clear(1000);
  CHECK_EQUAL(22, n);  // the rest of the distance (21 cycles) + the one that clears
  CHECK(o.state == CellState::Idle);
  // A sample of contact restarts it (a fresh cell: two retracts would reach the POSCORR envelope).
  init(cfg, st);
  in.force = pressing(0_q16);
  enter_force();
  o = run({CommandKind::Retract, {}});
  CHECK(o.state == CellState::Retract);
  in.force = pressing(0.5_q16);
  n = cycles_to_clear(30);
  CHECK_EQUAL(30, n);
  in.force = pressing(2.5_q16);
  o = run();
  CHECK(o.state == CellState::Retract);
  in.force = pressing(0.5_q16);
  n = cycles_to_clear(1000);
  CHECK_EQUAL(52, n);  // all of it again
  CHECK(o.state == CellState::Idle);
}

// The learned feedforward belongs to a program: another reference forgets it, the same one does not.
TEST(CellLoop, ANewReferenceForgetsTheLearntPathTheSameOneDoesNot) {
  st.learn.passes = 2;
  st.learn.valid_lo = 0;
  st.learn.valid_hi = 10;
  CHECK(run({CommandKind::SetForceRef, cfg.f_ref_n}).command_accepted);
  LONGS_EQUAL(2, st.learn.passes);
  CHECK(run({CommandKind::SetForceRef, 20_q16}).command_accepted);
  LONGS_EQUAL(0, st.learn.passes);
  st.learn.passes = 2;
  st.learn.valid_hi = 10;
  CHECK(run({CommandKind::ForgetPath, {}}).command_accepted);
  LONGS_EQUAL(0, st.learn.passes);
}

TEST(CellLoop, TareOnlyInIdle) {
  CHECK(run({CommandKind::Tare, {}}).tare_requested);
  enter_force();
  const CellOutputs o = run({CommandKind::Tare, {}});
  CHECK(!o.tare_requested && !o.command_accepted);
}

// --- faults injected in every active state -> the defined reaction ---

TEST(CellLoop, SensorTimeoutInApproachForceAndRetractRetractsThenHoldsAndStops) {
  for (int which = 0; which < 3; ++which) {
    enter_correcting(which, true);
    in.force.health.age_us = cfg.sensor_timeout_us + 1;
    CellOutputs o = run();
    CHECK(o.state == CellState::Fault);
    CHECK(o.fault == Fault::SensorTimeout);
    CHECK(st.faults.latched() == Fault::SensorTimeout);
    CHECK(o.rkorr.z > q16::zero());  // backing away
    CHECK(!o.stop);
    CHECK(!run({CommandKind::Reset, {}}).command_accepted);  // still retracting
    // A blind sensor never reports "clear": the retract runs to the envelope's edge and holds.
    int cycles = 0;
    while (st.sm.fault_retracting && cycles < 1000) {
      o = run();
      ++cycles;
    }
    CHECK(o.stop);
    CHECK(st.limiter.total.z == cfg.max_total_mm);
    CHECK(run().rkorr == Pose6{});
    in.force = pressing(0_q16);
    CHECK(run({CommandKind::Reset, {}}).command_accepted);
    CHECK(st.sm.state == CellState::Idle);
    CHECK(st.faults.latched() == Fault::None);
  }
}

TEST(CellLoop, ForceAboveLimitInForceRetractsUntilClear) {
  enter_force();
  in.force = pressing(cfg.force_limit_n + 1_q16);
  CellOutputs o = run();
  CHECK(o.fault == Fault::ForceAboveLimit);
  CHECK(o.state == CellState::Fault && st.sm.fault_retracting);
  CHECK(o.rkorr.z > q16::zero());
  in.force = pressing(0_q16);  // the blade left the belt
  for (int i = 0; i < 52; ++i) o = run();
  CHECK(!st.sm.fault_retracting);
  CHECK(o.stop);
}

TEST(CellLoop, ForceAboveLimitInIdleHoldsWithoutMoving) {
  in.force = pressing(cfg.force_limit_n + 1_q16);
  const CellOutputs o = run();
  CHECK(o.state == CellState::Fault);
  CHECK(!st.sm.fault_retracting);
  CHECK(o.rkorr == Pose6{});
  CHECK(o.stop);
}

TEST(CellLoop, RsiPacketsMissingHoldsInEveryCorrectingState) {
  for (int which = 0; which < 3; ++which) {
    enter_correcting(which, false);
    CHECK(on_rsi_gap(cfg, st, cfg.rsi_missing_limit_cycles) == Fault::None);
    CHECK(on_rsi_gap(cfg, st, cfg.rsi_missing_limit_cycles + 1u) == Fault::RsiPacketsMissing);
    CHECK(st.sm.state == CellState::Fault && !st.sm.fault_retracting);
    const CellOutputs o = run();  // the robot is back: hold and stop
    CHECK(o.rkorr == Pose6{});
    CHECK(o.stop);
  }
  init(cfg, st);
  CHECK(on_rsi_gap(cfg, st, 1000) == Fault::None);  // IDLE: nothing to miss
}

// A robot that restarts RSI (RSI_ON again) while the cell corrects has restarted (part of) its
// program: the cell must not keep pressing with the old integral and a zeroed POSCORR copy.
TEST(CellLoop, NewRsiSessionWhileCorrectingHoldsAndStopsInEveryCorrectingState) {
  for (int which = 0; which < 3; ++which) {  // APPROACH, FORCE, RETRACT
    enter_correcting(which, false, 20);  // a total and an integral to be stale
    CHECK(st.limiter.total.z != q16::zero());
    CHECK(restart_session(st) == Fault::RsiSessionRestarted);
    CHECK(st.sm.state == CellState::Fault && !st.sm.fault_retracting);
    CHECK(st.faults.latched() == Fault::RsiSessionRestarted);
    UNSIGNED_LONGS_EQUAL(1, st.faults.count(Fault::RsiSessionRestarted));
    CHECK(st.limiter.total == Pose6{});  // the robot's total restarted at 0: so does the copy
    const CellOutputs o = run();           // the new session's first packet: hold and stop
    CHECK(o.rkorr == Pose6{});
    CHECK(o.stop && !o.correcting);
    CHECK(!run({CommandKind::Approach, {}}).command_accepted);  // only reset leaves FAULT
    CHECK(run({CommandKind::Reset, {}}).state == CellState::Idle);
    CHECK(st.faults.latched() == Fault::None);
  }
}

TEST(CellLoop, NewRsiSessionInIdleOrFaultIsSilent) {
  CHECK(restart_session(st) == Fault::None);  // IDLE: the robot starts its program
  CHECK(st.sm.state == CellState::Idle);
  UNSIGNED_LONGS_EQUAL(0, st.faults.count(Fault::RsiSessionRestarted));
  CHECK(st.faults.latched() == Fault::None);
  enter_force();
  CHECK(on_rsi_gap(cfg, st, cfg.rsi_missing_limit_cycles + 1u) == Fault::RsiPacketsMissing);
  CHECK(restart_session(st) == Fault::None);  // FAULT: latched already, the first fault stays
  CHECK(st.faults.latched() == Fault::RsiPacketsMissing);
  UNSIGNED_LONGS_EQUAL(0, st.faults.count(Fault::RsiSessionRestarted));
  run({CommandKind::Reset, {}});
  CHECK(restart_session(st) == Fault::None);  // IDLE after the reset: the robot starts again
  in.force = pressing(0_q16);  // off the belt again
  CHECK(run({CommandKind::Enable, 1_q16}).state == CellState::Idle);
  CHECK(run({CommandKind::Approach, {}}).state == CellState::Approach);
}

TEST(CellLoop, RobotDelayCounterRisingPastLimitHolds) {
  enter_force();
  in.robot_delay_present = true;
  in.robot_delay = 100;
  run();
  in.robot_delay = 100 + cfg.rsi_late_limit + 1u;
  const CellOutputs o = run();
  CHECK(o.fault == Fault::RsiLate);
  CHECK(o.state == CellState::Fault && o.stop);
}

TEST(CellLoop, CorrectionEnvelopeInForceRetracts) {
  enter_force();
  in.force = pressing(3_q16);  // the force never comes: the controller keeps pressing in
  CellOutputs o{};
  int cycles = 0;
  while (o.state != CellState::Fault && cycles < 5000) {
    o = run();
    ++cycles;
  }
  CHECK(o.state == CellState::Fault);
  CHECK(st.faults.latched() == Fault::CorrectionLimit);
  CHECK(st.sm.fault_retracting);
  CHECK(-st.limiter.total.z <= cfg.max_total_mm);
  CHECK(o.rkorr.z > q16::zero());
}

TEST(CellLoop, RetractBlockedByEnvelopeWithForceStillHighHoldsAndStops) {
  enter_force();
  st.limiter.total_units[2] = 49900;  // already backed off to 4.99 mm, the edge is 5 mm
  in.force = pressing(10_q16);
  run({CommandKind::Retract, {}});
  const CellOutputs o = run();
  CHECK(o.state == CellState::Fault);
  CHECK(st.faults.latched() == Fault::CorrectionLimit);
  CHECK(o.stop);
}

TEST(CellLoop, LoopOverrunIsCountedNotLatched) {
  enter_force();
  in.last_step_us = cfg.step_budget_us + 1;
  const CellOutputs o = run();
  CHECK(o.state == CellState::Force);
  CHECK_EQUAL(1u, st.faults.count(Fault::LoopOverrun));
}

TEST(CellLoop, FaultLatchedByAnotherModuleDrivesTheStateMachine) {
  enter_force();
  st.faults.raise(Fault::CanBusOff);  // e.g. the sensor driver saw its bus go off (Retract)
  const CellOutputs o = run();
  CHECK(o.state == CellState::Fault);
  CHECK(st.sm.fault_retracting);
  CHECK(o.rkorr.z > q16::zero());
  init(cfg, st);
  st.faults.raise(Fault::SensorStartupFailed);  // Hold, in IDLE
  CHECK(run().state == CellState::Fault);
  CHECK(!st.sm.fault_retracting);
  CHECK(run({CommandKind::Reset, {}}).state == CellState::Idle);
  CHECK(st.faults.latched() == Fault::None);
}

TEST(CellLoop, FirstForceCycleKeepsTheApproachSpeed) {
  run({CommandKind::Enable, 1_q16});
  run({CommandKind::Approach, {}});
  in.force = pressing(cfg.contact_threshold_n + 0.01_q16);
  const CellOutputs o = run();
  CHECK(o.state == CellState::Force);
  // No derivative on the first cycle; the integral starts at the approach speed (in controller
  // units, up to its limit), so the robot keeps pressing instead of stopping.
  const q16 i0 = fx::min_of(model.approach_step_mm / cfg.pid.output_unit_mm, cfg.pid.i_limit);
  CHECK(o.pid.d_term == q16::zero());
  CHECK(o.pid.i_term >= i0 - q16::from_raw(4));
  CHECK(o.rkorr.z < q16::zero());
}

// Every sensor fault and the force limit, injected in each active state: all retract.
TEST(CellLoop, EverySensorFaultAndForceLimitRetractInEveryActiveState) {
  enum Inject { Timeout, Critical, Saturated, AboveLimit };
  const struct {
    Inject what;
    Fault expect;
  } cases[] = {{Timeout, Fault::SensorTimeout},
               {Critical, Fault::SensorCriticalStatus},
               {Saturated, Fault::GageSaturated},
               {AboveLimit, Fault::ForceAboveLimit}};
  for (const auto& k : cases)
    for (int which = 0; which < 3; ++which) {  // APPROACH, FORCE, RETRACT
      enter_correcting(which, true);
      const CellState before = st.sm.state;
      switch (k.what) {
        case Timeout: in.force.health.age_us = cfg.sensor_timeout_us + 1; break;
        case Critical: in.force.health.status = 1u << 6; break;  // bad calibration checksum
        case Saturated: in.force.health.saturated = true; break;
        case AboveLimit: in.force = pressing(cfg.force_limit_n + 0.5_q16); break;
      }
      const CellOutputs o = run();
      CHECK_TEXT(o.state == CellState::Fault, to_string(before));
      CHECK_TEXT(st.faults.latched() == k.expect, to_string(before));
      CHECK_TEXT(st.sm.fault_retracting, to_string(before));
      CHECK_TEXT(o.rkorr.z > q16::zero(), to_string(before));  // away from the belt at once
      CHECK(!o.stop);
    }
}

TEST(CellLoop, CorrectionEnvelopeDuringApproachRetracts) {
  run({CommandKind::Enable, 1_q16});
  run({CommandKind::Approach, {}});
  in.force = pressing(0_q16);  // the belt is further away than the envelope allows
  CellOutputs o{};
  int cycles = 0;
  while (o.state != CellState::Fault && cycles < 1000) {
    o = run();
    ++cycles;
  }
  CHECK(st.faults.latched() == Fault::CorrectionLimit);
  CHECK(st.sm.fault_retracting);
  // 5 mm at 0.02 mm per cycle: 250 pressing cycles, then the clipped one, then the fault.
  CHECK(cycles >= 250 && cycles <= 253);
}

TEST(CellLoop, ResetIsRefusedOutsideFaultAndClearsEverything) {
  CHECK(!run({CommandKind::Reset, {}}).command_accepted);  // IDLE: nothing to reset
  enter_force();
  CHECK(!run({CommandKind::Reset, {}}).command_accepted);
  st.faults.raise(Fault::RsiLate);  // Hold
  run();
  CHECK(st.sm.state == CellState::Fault);
  CHECK(run({CommandKind::Reset, {}}).command_accepted);
  CHECK(st.faults.latched() == Fault::None);
  CHECK(st.sm.enabled);  // enable survives a reset; approach again directly
  in.force = pressing(0_q16);
  CHECK(run({CommandKind::Approach, {}}).state == CellState::Approach);
}
