// The scripted fault sequence (docs/fault-sequence.md) on the lockstep runtime: each step from
// FORCE at 15 N on the virtual HAL (tests/host/runtime_rig.hpp), the fault and the reaction the
// cell shows compared with the table in the docs, which is the specification (read from the file).
#include <cstdio>
#include <string>

#include "tests/common/fault_sequence_spec.hpp"
#include "tests/host/runtime_rig.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using testrig::Rig;

namespace {

std::string fault_text(Fault f) {
  const FaultInfo* i = fault_info(f);
  return std::to_string(static_cast<unsigned>(f)) + " " + (i ? std::string(i->name) : "?");
}

// What the cell shows after a fault: FAULT and backing off (retract) or FAULT and still (hold).
std::string reaction(Rig& r, double z_at_fault) {
  if (r.state() != app::CellState::Fault) return "none";
  if (r.cell->loop_state().sm.fault_retracting) {
    r.run_ms(100);
    return r.robot.actual()[2] > z_at_fault + 0.01 ? "retract" : "retract (did not move off)";
  }
  // Hold: still, and <Stop> in the next reply (the robot may have gone silent: let it send one)
  r.robot_sends = true;
  r.cycle();
  return r.cell->last_output().stop && !r.robot.running() ? "hold" : "hold (no <Stop>)";
}

void check_step(const std::string& step, const std::string& fault, const std::string& react) {
  // read each time: a static would count as a leak in CppUTest
  const auto table = testspec::fault_sequence_spec(std::string(BF_SOURCE_DIR) + "/docs/fault-sequence.md");
  const auto it = table.find(step);
  CHECK_TEXT(it != table.end(), ("docs/fault-sequence.md has no row '" + step + "'").c_str());
  std::printf("\n  | %s | %s | %s | (lockstep runtime)", step.c_str(), fault.c_str(), react.c_str());
  STRCMP_EQUAL(it->second.fault.c_str(), fault.c_str());
  STRCMP_EQUAL(it->second.reaction.c_str(), react.c_str());
}

// Runs `inject` in FORCE, then until FAULT (at most `cycles`); the step's row.
template <class Inject>
void fault_step(const std::string& step, Inject inject, int cycles = 300) {
  Rig r;
  CHECK(r.to_force());
  r.run_ms(800);
  CHECK(r.cell->faults().latched() == Fault::None);
  inject(r);
  const double z0 = r.robot.actual()[2];
  r.run_until([&] { return r.state() == app::CellState::Fault; }, cycles);
  check_step(step, r.cell->faults().latched() == Fault::None ? "none" : fault_text(r.cell->faults().latched()), reaction(r, z0));
}

}  // namespace

TEST_GROUP(FaultSequence){};

TEST(FaultSequence, SensorSilent) {
  fault_step("sensor silent", [](Rig& r) { r.sensor->faults().no_answer = emulators::AtiFaultInjection::kForever; });
}

TEST(FaultSequence, CanBusOff) {
  fault_step("CAN bus-off", [](Rig& r) { r.cell_can->force_bus_off(true); });
}

TEST(FaultSequence, AtiSaturation) {
  fault_step("ATI saturation", [](Rig& r) { r.sensor->faults().saturate_gage = 2; });
}

TEST(FaultSequence, RsiLoss) {
  fault_step("RSI loss", [](Rig& r) { r.robot_sends = false; });
}

TEST(FaultSequence, RefusedWrite) {
  Rig r;
  CHECK(r.to_force());
  r.run_ms(800);
  const std::uint32_t abort = r.sdo_write_q16(0x2204, 3.0);  // contact threshold: not live
  r.run_ms(200);
  char fault[64];
  std::snprintf(fault, sizeof fault, "none: SDO abort 0x%08X", static_cast<unsigned>(abort));
  const bool unchanged = r.cell->config().contact_threshold_n == params::default_param_set().cell.contact_threshold_n;
  const bool going_on = r.state() == app::CellState::Force && r.cell->faults().latched() == Fault::None;
  check_step("refused write", fault, going_on && unchanged ? "none: FORCE goes on, the value is unchanged" : "changed");
}
