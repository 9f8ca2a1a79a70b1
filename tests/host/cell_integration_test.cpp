// The whole cell on the virtual HAL, end to end: runtime::CellRuntime (tests/host/runtime_rig.hpp:
// the CANopen node on the bus, commands as SDO writes) with the real ATI driver on a
// VirtualCanBus talking to the NETCANOEM emulator, the real RSI link on a VirtualDatagramNet
// answering the KUKA robot emulator (lockstep, 4 ms cycles), gravity compensation in between.
// The contact is a spring between the robot's actual Z and a belt surface below the start pose;
// the emulator turns the resulting wrench into raw gages (offset, noise, rounding) in the sensor
// frame of the robot's orientation, so the force the cell sees went through every layer.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "tests/host/runtime_rig.hpp"
#include "firmware/app/cell_config_check.hpp"
#include "firmware/sensing/frames.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::app;

namespace {

using testrig::Rig;

struct Band {
  double min = 1e9, max = -1e9, sq = 0;
  int n = 0;
  void add(double e) { min = std::min(min, e); max = std::max(max, e); sq += e * e; ++n; }
  double rms() const { return n ? std::sqrt(sq / n) : 0.0; }
};

}  // namespace

TEST_GROUP(CellIntegration){};

TEST(CellIntegration, EndToEndApproachForceRetractOnVirtualHal) {
  Rig r;
  CHECK(r.to_force());
  const double z_contact = r.robot.actual()[2];
  r.run_ms(1500);  // ramp 2 -> 15 N at 20 N/s and settle
  Band b;
  for (int i = 0; i < 250; ++i) {
    r.cycle();
    b.add(r.true_force - 15.0);
  }
  std::printf("\n[cell_integration] virtual HAL, emulated ATI + KUKA, F_ref 15 N, 1 s steady: true force error "
              "%.3f..%.3f N, rms %.3f N; cell's compensated F_n %.3f N; packets %u, late %llu, loop max %u us\n",
              b.min, b.max, b.rms(), r.cell->last_output().f_normal_n.to_double(), r.cell->counters().packets,
              static_cast<unsigned long long>(r.robot.counters().late), r.cell->counters().step_max_us);
  CHECK(b.max < 0.5 && b.min > -0.5);
  CHECK(r.robot.running());
  CHECK_EQUAL(0u, r.robot.counters().late);
  CHECK(r.cell->faults().latched() == Fault::None);
  CHECK(z_contact < 800.0);
  // The robot's integrated correction and the cell's limiter total agree (RELATIVE RKorr).
  CHECK(std::abs(r.robot.total_correction()[2] - r.cell->loop_state().limiter.total.z.to_double()) < 1e-3);
  CHECK(std::abs(r.cell->status().correction_mm.to_double() + r.robot.total_correction()[2]) < 1e-3);

  CHECK(r.cell->command({CommandKind::Retract, {}}));
  r.run_until([&] { return r.state() == CellState::Idle; }, 1000);
  CHECK(r.state() == CellState::Idle);
  CHECK(r.true_force == 0.0);
  CHECK(r.robot.running());
}

TEST(CellIntegration, ReferenceChangeRampsAndOutOfRangeIsRefused) {
  Rig r;
  CHECK(r.to_force());
  r.run_ms(1500);
  CHECK(!r.cell->command({CommandKind::SetForceRef, q16::from_int(35)}));
  CHECK_EQUAL(1u, r.cell->faults().count(Fault::ReferenceOutOfRange));
  CHECK(r.cell->command({CommandKind::SetForceRef, q16::from_int(20)}));
  r.run_ms(100);
  const double mid = r.cell->status().f_ref_now_n.to_double();
  CHECK(mid > 15.5 && mid < 18.0);  // 20 N/s: 2 N in 100 ms
  r.run_ms(1200);
  CHECK(std::abs(r.true_force - 20.0) < 0.5);
}

TEST(CellIntegration, SilentSensorInForceRetracts) {
  Rig r;
  CHECK(r.to_force());
  r.run_ms(500);
  r.sensor->faults().no_answer = emulators::AtiFaultInjection::kForever;
  const double z0 = r.robot.actual()[2];
  r.run_until([&] { return r.state() == CellState::Fault; }, 100);
  CHECK(r.state() == CellState::Fault);
  CHECK(r.cell->faults().latched() == Fault::SensorTimeout);
  CHECK(r.cell->loop_state().sm.fault_retracting);
  r.run_ms(100);
  CHECK(r.robot.actual()[2] > z0);  // moving away from the belt
  CHECK(r.cell->faults().count(Fault::SensorNoAnswer) > 0);
}

// The emulated MCU's relaxed limits (sim cell --relaxed-limits): 50 ms per ATI request, samples
// trusted for 200 ms, the sensor timed out at 500 ms. The stale force keeps the controller
// pressing for the first 200 ms (by design: force_max_age_us), then it holds; at the timeout the
// retract starts from where the tool is, which is the place to compare with.
TEST(CellIntegration, SilentSensorInForceRetractsWithRelaxedLimits) {
  app::CellConfig cfg = app::default_cell_config();
  cfg.force_max_age_us = 200'000;
  cfg.sensor_timeout_us = 500'000;
  cfg.ati.response_timeout_ns = 50'000'000;
  cfg.step_budget_us = 100'000;
  cfg.rsi_missing_limit_cycles = 100;
  Rig r(testrig::rig_params(cfg));
  CHECK(r.to_force());
  r.run_ms(500);
  r.sensor->faults().no_answer = emulators::AtiFaultInjection::kForever;
  r.run_until([&] { return r.state() == CellState::Fault; }, 1000);
  CHECK(r.state() == CellState::Fault);
  LONGS_EQUAL(static_cast<int>(Fault::SensorTimeout), static_cast<int>(r.cell->faults().latched()));
  CHECK(r.cell->loop_state().sm.fault_retracting);
  const double z_fault = r.robot.actual()[2];
  r.run_ms(100);
  CHECK(r.cell->loop_state().sm.fault_retracting);
  CHECK(r.robot.actual()[2] > z_fault + 0.5);  // backing away from the belt
}

// The session gap equal to the packets-missing limit (valid): a robot that stops sending while
// the cell presses is still RsiPacketsMissing (Hold), not a silent end of session.
TEST(CellIntegration, RobotSilentWithTheSessionGapAtTheLimitHolds) {
  app::CellConfig cfg = app::default_cell_config();
  cfg.rsi_missing_limit_cycles = 100;
  cfg.rsi.session.gap_cycles = 100;
  CHECK(app::validate(cfg) == Fault::None);
  Rig r(testrig::rig_params(cfg));
  CHECK(r.to_force());
  r.run_ms(200);
  r.robot_sends = false;
  r.run_ms(600);  // 150 cycles of 4 ms
  CHECK(r.state() == CellState::Fault);
  LONGS_EQUAL(static_cast<int>(Fault::RsiPacketsMissing), static_cast<int>(r.cell->faults().latched()));
}

TEST(CellIntegration, CriticalStatusAndSaturationRetract) {
  {
    Rig r;
    CHECK(r.to_force());
    r.sensor->faults().status_bits = sensing::ati::status::kSupplyLow;
    r.run_until([&] { return r.state() == CellState::Fault; }, 100);
    CHECK(r.cell->faults().latched() == Fault::SensorCriticalStatus);
    CHECK(r.cell->loop_state().sm.fault_retracting);
  }
  {
    Rig r;
    CHECK(r.to_force());
    r.sensor->faults().saturate_gage = 2;
    r.run_until([&] { return r.state() == CellState::Fault; }, 100);
    CHECK(r.cell->faults().latched() == Fault::GageSaturated);
    CHECK(r.cell->loop_state().sm.fault_retracting);
  }
}

TEST(CellIntegration, ForceAboveLimitRetractsOffTheBelt) {
  Rig r;
  CHECK(r.to_force());
  r.run_ms(1000);
  r.world.extra_n = 40.0;  // a knock: 15 + 40 N
  r.run_until([&] { return r.state() == CellState::Fault; }, 100);
  CHECK(r.cell->faults().latched() == Fault::ForceAboveLimit);
  r.world.extra_n = 0.0;
  r.run_until([&] { return !r.cell->loop_state().sm.fault_retracting; }, 2000);
  CHECK(r.true_force == 0.0);
  CHECK(r.cell->last_output().stop);
  // <Stop>1</Stop> reached the robot: it ended the sensor-guided motion.
  r.run_ms(20);
  CHECK(r.robot.stop_reason() == emu::StopReason::StopRequested);
}

TEST(CellIntegration, RobotSilentWhileCorrectingHolds) {
  Rig r;
  CHECK(r.to_force());
  r.run_ms(500);
  r.robot_sends = false;
  r.run_ms(40);  // 10 cycles without a packet, limit 5
  CHECK(r.state() == CellState::Fault);
  CHECK(r.cell->faults().latched() == Fault::RsiPacketsMissing);
  CHECK(!r.cell->loop_state().sm.fault_retracting);
}

TEST(CellIntegration, CommandsAndStatusForTheParameterService) {
  Rig r;
  r.run_ms(300);
  CHECK(r.sdo_write(0x2011, 0, 1, 1) == 0x08000022);  // approach: not enabled
  CHECK(r.sdo_write(0x2010, 0, 1, 1) == 0);
  CHECK(r.sdo_write(0x2011, 0, 1, 1) == 0);
  const app::CellStatus st = r.cell->status();
  CHECK(st.state == CellState::Approach && st.correcting);
  CHECK(r.sdo_write_q16(0x2204, 3.0) == 0x08000022);  // contact threshold: not live, not while correcting
  CHECK(r.cell->config().contact_threshold_n == q16::from_int(2));
  CHECK(r.sdo_write_q16(0x2200, 10.0) == 0);  // F_ref: live
  CHECK(r.cell->config().f_ref_n == q16::from_int(10));
  CHECK(r.sdo_write(0x2012, 0, 1, 1) == 0);   // retract
  r.run_until([&] { return r.state() == CellState::Idle; }, 500);
  CHECK(r.sdo_write_q16(0x2204, 3.0) == 0);
  CHECK(r.cell->config().contact_threshold_n == q16::from_int(3));
  CHECK(r.sdo_write_q16(0x2200, 31.0) != 0);  // outside the working range: refused
  CHECK(r.cell->config().f_ref_n == q16::from_int(10));
}
