#include "firmware/app/supervisor.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::app;
using namespace bf::fx::literals;

namespace {
SupervisorInputs healthy(CellState st, q16 force = 15_q16) {
  SupervisorInputs in;
  in.state = st;
  in.sensor = {true, 1000, 0, false};
  in.normal_force_n = force;
  in.robot_delay_present = true;
  in.robot_delay = 0;
  in.last_step_us = 100;
  return in;
}
}  // namespace

TEST_GROUP(Supervisor) {
  CellConfig cfg = default_cell_config();
  SupervisorState st{};
  FaultLog log{};
};

TEST(Supervisor, HealthyForceCycleRaisesNothing) {
  const Verdict v = supervise(cfg, st, log, healthy(CellState::Force));
  CHECK(v.fault == Fault::None);
  CHECK(v.reaction == Reaction::Count);
  CHECK(log.latched() == Fault::None);
}

TEST(Supervisor, SensorTimeoutRetractsInEveryActiveStateOnly) {
  for (CellState s : {CellState::Approach, CellState::Force, CellState::Retract}) {
    FaultLog l;
    SupervisorState ss;
    SupervisorInputs in = healthy(s);
    in.sensor.age_us = cfg.sensor_timeout_us + 1;
    const Verdict v = supervise(cfg, ss, l, in);
    CHECK(v.fault == Fault::SensorTimeout);
    CHECK(v.reaction == Reaction::Retract);
    CHECK(l.latched() == Fault::SensorTimeout);
  }
  SupervisorInputs in = healthy(CellState::Idle);
  in.sensor.valid = false;
  CHECK(supervise(cfg, st, log, in).fault == Fault::None);  // IDLE: not correcting, not watched
}

TEST(Supervisor, TimeoutBoundaryIsInclusive) {
  SupervisorInputs in = healthy(CellState::Force);
  in.sensor.age_us = cfg.sensor_timeout_us;
  CHECK(supervise(cfg, st, log, in).fault == Fault::None);
}

TEST(Supervisor, CriticalStatusBitsRetractWarningBitsDoNot) {
  for (int bit = 0; bit < 16; ++bit) {
    FaultLog l;
    SupervisorState ss;
    SupervisorInputs in = healthy(CellState::Force);
    in.sensor.status = static_cast<std::uint16_t>(1u << bit);
    const bool critical = (bit >= 1 && bit <= 7) || bit == 11 || bit == 12;
    const Verdict v = supervise(cfg, ss, l, in);
    CHECK_EQUAL(critical, v.fault == Fault::SensorCriticalStatus);
  }
}

TEST(Supervisor, GageSaturationRetracts) {
  SupervisorInputs in = healthy(CellState::Approach);
  in.sensor.saturated = true;
  const Verdict v = supervise(cfg, st, log, in);
  CHECK(v.fault == Fault::GageSaturated && v.reaction == Reaction::Retract);
}

TEST(Supervisor, ForceAboveLimitRetractsWhenActiveAndLatchesInIdle) {
  SupervisorInputs in = healthy(CellState::Force, cfg.force_limit_n + q16::from_raw(1));
  CHECK(supervise(cfg, st, log, in).fault == Fault::ForceAboveLimit);
  FaultLog l2;
  in = healthy(CellState::Idle, -(cfg.force_limit_n + 1_q16));  // pulled, also beyond the limit
  const Verdict v = supervise(cfg, st, l2, in);
  CHECK(v.fault == Fault::ForceAboveLimit);
  CellEvent ev{};
  CHECK(fault_event(v, ev) && ev == CellEvent::FaultRetract);  // the table turns it into a hold in IDLE
}

TEST(Supervisor, ForceExactlyAtLimitIsAllowed) {
  CHECK(supervise(cfg, st, log, healthy(CellState::Force, cfg.force_limit_n)).fault == Fault::None);
}

TEST(Supervisor, CorrectionLimitRetractsWhilePressingNotWhileRetracting) {
  SupervisorInputs in = healthy(CellState::Force);
  in.correction_limited = true;
  CHECK(supervise(cfg, st, log, in).fault == Fault::CorrectionLimit);
  FaultLog l2;
  in.state = CellState::Retract;
  CHECK(supervise(cfg, st, l2, in).fault == Fault::None);
}

TEST(Supervisor, RsiLateHoldsWhenDelayCounterRisesPastLimit) {
  SupervisorInputs in = healthy(CellState::Force);
  in.robot_delay = 7;
  CHECK(supervise(cfg, st, log, in).fault == Fault::None);  // base taken: 7
  in.robot_delay = 7 + cfg.rsi_late_limit;
  CHECK(supervise(cfg, st, log, in).fault == Fault::None);
  in.robot_delay = 8 + cfg.rsi_late_limit;
  const Verdict v = supervise(cfg, st, log, in);
  CHECK(v.fault == Fault::RsiLate && v.reaction == Reaction::Hold);
}

TEST(Supervisor, RsiGapHoldsOnlyWhileCorrecting) {
  CHECK(check_rsi_gap(cfg, log, CellState::Force, cfg.rsi_missing_limit_cycles).fault == Fault::None);
  const Verdict v = check_rsi_gap(cfg, log, CellState::Force, cfg.rsi_missing_limit_cycles + 1u);
  CHECK(v.fault == Fault::RsiPacketsMissing && v.reaction == Reaction::Hold);
  FaultLog l2;
  CHECK(check_rsi_gap(cfg, l2, CellState::Idle, 1000).fault == Fault::None);
}

TEST(Supervisor, ContactLostIsCountedAfterConfiguredCycles) {
  SupervisorInputs in = healthy(CellState::Force, 0.5_q16);
  for (int i = 1; i < cfg.contact_lost_cycles; ++i) CHECK(supervise(cfg, st, log, in).fault == Fault::None);
  const Verdict v = supervise(cfg, st, log, in);
  CHECK(v.fault == Fault::ContactLost && v.reaction == Reaction::Count);
  CHECK(log.latched() == Fault::None);
  CHECK_EQUAL(1u, log.count(Fault::ContactLost));
}

TEST(Supervisor, LoopOverrunCountedEvenInFault) {
  SupervisorInputs in = healthy(CellState::Fault);
  in.last_step_us = cfg.step_budget_us + 1;
  CHECK(supervise(cfg, st, log, in).fault == Fault::LoopOverrun);
  CHECK_EQUAL(1u, log.count(Fault::LoopOverrun));
  CHECK(log.latched() == Fault::None);
}

TEST(Supervisor, FirstLatchingFaultDecidesTheCycle) {
  SupervisorInputs in = healthy(CellState::Force, 100_q16);  // above limit ...
  in.sensor.saturated = true;                                // ... and saturated
  in.last_step_us = cfg.step_budget_us + 1;                  // ... and overrun
  const Verdict v = supervise(cfg, st, log, in);
  CHECK(v.fault == Fault::GageSaturated);
  CHECK(log.latched() == Fault::GageSaturated);
  CHECK_EQUAL(1u, log.count(Fault::ForceAboveLimit));
  CHECK_EQUAL(1u, log.count(Fault::LoopOverrun));
}

TEST(Supervisor, NothingNewIsRaisedInFault) {
  SupervisorInputs in = healthy(CellState::Fault, 100_q16);
  in.sensor.valid = false;
  CHECK(supervise(cfg, st, log, in).fault == Fault::None);
}
