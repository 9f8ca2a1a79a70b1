// Live configuration, as a PLC sees it (docs/cell-loop.md, "Live configuration"): every parameter
// row written over SDO through the runtime's CANopen node on a virtual CAN bus, with the cell
// pressing on the emulated belt (tests/host/runtime_rig.hpp). Every live row: its effect within
// the stated cycles, bumpless. Every row that is not live: refused while correcting with abort
// 0x08000022 (never accepted and ignored), taken when written in IDLE.
#include <cmath>
#include <cstdio>
#include <vector>

#include "firmware/params/param_table.hpp"
#include "tests/host/runtime_rig.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using bf::testrig::Rig;
using fx::q16;

namespace {

constexpr std::uint32_t kDeviceState = 0x08000022;

std::vector<const params::ParamDef*> config_rows(bool live) {
  std::vector<const params::ParamDef*> v;
  for (const auto& r : params::kParamRows)
    if (r.source == params::Source::Config && r.access != params::Access::Ro && r.live == live) v.push_back(&r);
  return v;
}

// Another value in the row's range (its first element), so that an ignored write would show.
std::int64_t other_value(const params::ParamDef& r, std::int64_t cur) { return cur < r.max ? cur + 1 : cur - 1; }

// Cycles the rig in FORCE, returning the correction sent along Z each cycle.
std::vector<double> corrections(Rig& r, int cycles) {
  std::vector<double> u;
  for (int i = 0; i < cycles; ++i) {
    r.cycle();
    u.push_back(r.cell->last_output().rkorr.z.to_double());
  }
  return u;
}

double max_step(const std::vector<double>& u) {
  double m = 0;
  for (std::size_t i = 1; i < u.size(); ++i) m = std::max(m, std::abs(u[i] - u[i - 1]));
  return m;
}

}  // namespace

TEST_GROUP(RuntimeLiveConfig){};

// 0x2200 mid-FORCE: the reference in use ramps from its present value to the new one at
// f_ref_ramp (20 N/s: 2 N per 100 ms), starting the cycle after the write; the force follows.
TEST(RuntimeLiveConfig, FRefWrittenInForceRampsFromThePresentReference) {
  Rig r;
  CHECK(r.to_force());
  r.run_ms(1500);
  DOUBLES_EQUAL(15.0, r.cell->status().f_ref_now_n.to_double(), 1e-3);
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write_q16(0x2200, 20.0));  // answered after the cycle's reply
  DOUBLES_EQUAL(15.0, r.cell->status().f_ref_now_n.to_double(), 1e-3);  // that step ran before it
  r.cycle();  // the cycle after the write
  const double after_write = r.cell->status().f_ref_now_n.to_double();
  CHECK(after_write > 15.0 && after_write <= 15.0 + 0.08 + 1e-3);  // at most one ramp step (20 N/s * 4 ms)
  r.run_ms(100);
  const double mid = r.cell->status().f_ref_now_n.to_double();
  DOUBLES_EQUAL(after_write + 2.0, mid, 0.1);
  r.run_ms(1400);
  DOUBLES_EQUAL(20.0, r.cell->status().f_ref_now_n.to_double(), 1e-3);
  DOUBLES_EQUAL(20.0, r.true_force, 0.5);
  std::int64_t raw = 0;
  UNSIGNED_LONGS_EQUAL(0, r.sdo_read(0x3007, 0, &raw));  // telemetry f_ref_now_n
  DOUBLES_EQUAL(20.0, q16::from_raw(static_cast<std::int32_t>(raw)).to_double(), 1e-3);
  CHECK(r.cell->faults().latched() == Fault::None);
}

// 0x2200 in IDLE: the next approach ramps to it from the force at contact.
TEST(RuntimeLiveConfig, FRefWrittenInIdleIsTheNextApproachsReference) {
  Rig r;
  r.run_ms(100);
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write_q16(0x2200, 10.0));
  CHECK(r.to_force());
  r.run_ms(1500);
  DOUBLES_EQUAL(10.0, r.cell->status().f_ref_now_n.to_double(), 1e-3);
  DOUBLES_EQUAL(10.0, r.true_force, 0.5);
}

// 0x2201 mid-FORCE: the next reference change ramps at the new rate (5 N/s: 0.5 N per 100 ms).
TEST(RuntimeLiveConfig, RampRateWrittenInForceSetsTheNextRamp) {
  Rig r;
  CHECK(r.to_force());
  r.run_ms(1500);
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write_q16(0x2201, 5.0));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write_q16(0x2200, 18.0));
  const double f0 = r.cell->status().f_ref_now_n.to_double();
  r.run_ms(400);
  DOUBLES_EQUAL(f0 + 2.0, r.cell->status().f_ref_now_n.to_double(), 0.05);  // 5 N/s, not 20
}

// 0x2100-0x2102 mid-FORCE: two identical cells, one writes the present gain again (no change),
// the other a new one. From the cycle after the write the controller uses the new base gain (its
// scheduled gain moves by the change) and the corrections differ; the correction does not jump:
// the largest cycle-to-cycle change after the write stays within the unchanged twin's.
TEST(RuntimeLiveConfig, GainsWrittenInForceChangeTheNextCorrectionWithoutAJump) {
  struct Case {
    std::uint16_t index;
    double factor;
  };
  for (const Case c : {Case{0x2100, 0.75}, Case{0x2101, 0.75}, Case{0x2102, 0.75}}) {
    Rig same, changed;
    CHECK(same.to_force());
    CHECK(changed.to_force());
    same.run_ms(1000);
    changed.run_ms(1000);
    std::int64_t cur = 0;
    UNSIGNED_LONGS_EQUAL(0, changed.sdo_read(c.index, 0, &cur));
    (void)same.sdo_read(c.index, 0, &cur);
    const auto before = corrections(same, 50);
    (void)corrections(changed, 50);
    const auto gains_before = changed.cell->last_output().pid.gains;
    const std::int64_t next = static_cast<std::int64_t>(std::llround(static_cast<double>(cur) * c.factor));
    UNSIGNED_LONGS_EQUAL(0, same.sdo_write(c.index, 0, cur, 4));
    UNSIGNED_LONGS_EQUAL(0, changed.sdo_write(c.index, 0, next, 4));  // answered after that cycle's reply
    same.cycle();
    changed.cycle();  // the cycle after the write runs the new gain
    const auto g = changed.cell->last_output().pid.gains;
    const auto g_same = same.cell->last_output().pid.gains;
    const double dk = q16::from_raw(static_cast<std::int32_t>(next - cur)).to_double();
    const double moved = c.index == 0x2100 ? g.kp.to_double() - g_same.kp.to_double()
                         : c.index == 0x2101 ? g.ki.to_double() - g_same.ki.to_double()
                                             : g.kd.to_double() - g_same.kd.to_double();
    DOUBLES_EQUAL(dk, moved, 0.01);
    (void)gains_before;
    const auto u_same = corrections(same, 100);
    const auto u_changed = corrections(changed, 100);
    double diff = 0;
    for (std::size_t i = 0; i < u_same.size(); ++i) diff = std::max(diff, std::abs(u_same[i] - u_changed[i]));
    std::printf("\n[live] 0x%04X x%.1f: max |u_changed - u_same| %.5f mm; max step %.5f mm (twin %.5f, before %.5f)",
                c.index, c.factor, diff, max_step(u_changed), max_step(u_same), max_step(before));
    CHECK(diff > 0.0);                                                // it changed the correction
    CHECK(max_step(u_changed) <= 1.5 * std::max(max_step(u_same), max_step(before)) + 1e-4);  // no jump
    CHECK(changed.state() == app::CellState::Force);
    CHECK(changed.cell->faults().latched() == Fault::None);
  }
}

// 0x1017, 0x1800:05, 0x1801:05 mid-FORCE (operational, unlocked): the node's timers take the new
// periods at once.
TEST(RuntimeLiveConfig, HeartbeatAndTpdoPeriodsWrittenInForce) {
  Rig r;
  CHECK(r.to_force());
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x2000, 0, params::kUnlockSignature, 4));
  r.nmt(0x01);  // operational: telemetry on
  r.run_ms(100);
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x2000, 0, params::kUnlockSignature, 4));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x1800, 5, 20, 2));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x1801, 5, 40, 2));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x1017, 0, 200, 2));
  r.run_ms(20);
  const std::uint64_t t0 = r.clock.now_ns();
  r.run_ms(1000);
  const auto n1 = r.frames(0x180u + r.node, t0).size();
  const auto n2 = r.frames(0x280u + r.node, t0).size();
  const auto hb = r.frames(0x700u + r.node, t0).size();
  std::printf("\n[live] in 1 s after the writes: TPDO1 %zu, TPDO2 %zu, heartbeats %zu", n1, n2, hb);
  CHECK(n1 >= 49 && n1 <= 51);  // every 20 ms
  CHECK(n2 >= 24 && n2 <= 26);  // every 40 ms
  CHECK(hb >= 4 && hb <= 6);    // every 200 ms
  CHECK(r.state() == app::CellState::Force);
}

// Every row that is not live, written with another value while the cell presses: abort
// 0x08000022, the value unchanged in the node and in the runtime, the cell still in FORCE.
TEST(RuntimeLiveConfig, EveryNotLiveRowIsRefusedWhileCorrecting) {
  Rig r;
  CHECK(r.to_force());
  const auto rows = config_rows(false);
  int tested = 0;
  for (const params::ParamDef* row : rows) {
    const std::uint8_t sub = row->count == 0 ? row->sub : row->sub;
    if (row->type == params::PType::Str) {
      // a 4-character expedited download ("Test")
      UNSIGNED_LONGS_EQUAL(kDeviceState, r.sdo_write(row->index, sub, 0x74736554, 4));
      ++tested;
      continue;
    }
    const std::int64_t cur = row->get(r.cell->node().params(), 0);
    const std::uint32_t a = r.sdo_write(row->index, sub, other_value(*row, cur), params::type_size(row->type));
    if (a != kDeviceState) std::printf("\n[live] row 0x%04X:%u %s: abort 0x%08X", row->index, sub, row->name.data(), a);
    UNSIGNED_LONGS_EQUAL(kDeviceState, a);
    CHECK_EQUAL(cur, row->get(r.cell->node().params(), 0));
    CHECK_EQUAL(cur, row->get(r.cell->params(), 0));
    ++tested;
  }
  std::printf("\n[live] %d not-live rows refused while correcting (of %zu config rows)", tested,
              rows.size() + config_rows(true).size());
  CHECK(r.state() == app::CellState::Force);
  CHECK(r.cell->faults().latched() == Fault::None);
  // A restore (0x1011) is refused too: no reset under a moving robot.
  UNSIGNED_LONGS_EQUAL(kDeviceState, r.sdo_write(0x1011, 1, params::kLoadSignature, 4));
}

// Written in IDLE a row that is not live is taken by the runtime (or refused by the set's
// cross-checks, never accepted and ignored); written back it is the old value again.
TEST(RuntimeLiveConfig, EveryNotLiveRowWrittenInIdleIsTakenByTheRuntime) {
  Rig r;
  r.run_ms(300);
  int taken = 0, refused = 0;
  for (const params::ParamDef* row : config_rows(false)) {
    if (row->type == params::PType::Str || row->index == 0x2F00) continue;  // (sen_type: below; node ID: at reset)
    const std::int64_t cur = row->get(r.cell->params(), 0);
    const std::int64_t v = other_value(*row, cur);
    const std::uint32_t a = r.sdo_write(row->index, row->sub, v, params::type_size(row->type));
    if (a == 0) {
      CHECK_EQUAL(v, row->get(r.cell->params(), 0));
      ++taken;
      UNSIGNED_LONGS_EQUAL(0, r.sdo_write(row->index, row->sub, cur, params::type_size(row->type)));
      CHECK_EQUAL(cur, row->get(r.cell->params(), 0));
    } else {
      CHECK_EQUAL(cur, row->get(r.cell->params(), 0));
      ++refused;
    }
  }
  std::printf("\n[live] IDLE: %d not-live rows taken at once, %d refused by the cross-checks", taken, refused);
  CHECK(taken > 60);
}

// A row that is not live, written in IDLE, drives the next approach: 0x2205 approach speed 8 mm/s
// -> 0.032 mm per 4 ms cycle toward the belt.
TEST(RuntimeLiveConfig, ApproachSpeedWrittenInIdleDrivesTheNextApproach) {
  Rig r;
  r.run_ms(300);
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write_q16(0x2205, 8.0));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x2010, 0, 1, 1));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x2011, 0, 1, 1));
  r.cycle();
  CHECK(r.state() == app::CellState::Approach);
  DOUBLES_EQUAL(0.032, std::abs(r.cell->last_output().step_belt_mm.to_double()), 1e-3);
}

// A restore (0x1011) and an NMT reset node in IDLE: the defaults go through the same apply path.
TEST(RuntimeLiveConfig, RestoreAndResetNodeAppliesTheDefaults) {
  Rig r;
  r.run_ms(100);
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write_q16(0x2200, 12.0));
  CHECK(r.cell->config().f_ref_n == q16::from_int(12));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x1011, 1, params::kLoadSignature, 4));
  CHECK(r.cell->config().f_ref_n == q16::from_int(12));  // the defaults are stored, not yet active
  const auto applied = r.cell->counters().sets_applied;
  r.nmt(0x81);
  r.run_ms(20);
  CHECK(r.cell->counters().sets_applied > applied);
  CHECK(r.cell->config().f_ref_n == q16::from_int(15));
  CHECK(r.cell->config().rsi.robot.ipv4 == 0);  // the default accepts no robot until configured
}

// limits.sensor_timeout_us is also the ATI driver's loss limit: a write in IDLE is taken by the
// running driver without restarting the sensor (a restart would cost its ~0.3 s start-up, and
// under load a 106), and a silence shorter than the new limit latches nothing.
TEST(RuntimeLiveConfig, SensorTimeoutWrittenInIdleReachesTheDriverWithoutARestart) {
  Rig r;
  r.run_ms(600);
  CHECK(r.cell->driver().state() == sensing::ati::AtiState::Running);
  const std::uint32_t startups = r.cell->driver().stats().startups;
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x2216, 0, 200000, 4));  // 200 ms
  r.run_ms(100);
  UNSIGNED_LONGS_EQUAL(startups, r.cell->driver().stats().startups);
  CHECK(r.cell->driver().state() == sensing::ati::AtiState::Running);
  UNSIGNED_LONGS_EQUAL(200000000ULL, r.cell->driver().config().lost_timeout_ns);
  r.sensor->faults().no_answer = emulators::AtiFaultInjection::kForever;
  r.run_ms(100);  // silent for 100 ms: under the new limit (the old 20 ms would have latched 101)
  CHECK(r.cell->loop_state().faults.latched() == Fault::None);
  r.run_ms(200);
  CHECK(r.cell->loop_state().faults.latched() == Fault::SensorTimeout);
}
