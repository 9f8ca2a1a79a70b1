// The first latching fault decides the reaction also when a second fault comes in the same main-
// loop pass (found by the soak, tests/soak): a bus-off (503, Retract) latched by poll_can() in the
// pass in which the RSI gap watch in tick() passed rsi_missing_limit_cycles (206, Hold) used to
// end in FAULT holding: the gap watch dispatched its Hold before the latched fault's Retract.
#include "tests/host/runtime_rig.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using testrig::Rig;

TEST_GROUP(RuntimeLatchOrder){};

TEST(RuntimeLatchOrder, BusOffInThePassTheRsiGapIsReportedRetracts) {
  Rig r;
  CHECK(r.to_force());
  r.run_ms(400);
  r.robot_sends = false;
  // Main-loop passes until the one in which the gap watch will report (cycles > limit).
  const std::uint64_t t0 = r.clock.now_ns() - 4'000'000u + testrig::kSubstepNs;  // the last packet's pass
  const std::uint64_t limit_ns = (std::uint64_t{r.cell->config().rsi_missing_limit_cycles} + 1) * 4'000'000u;
  while (r.clock.now_ns() + testrig::kSubstepNs < t0 + limit_ns) r.substep();
  CHECK(r.state() == app::CellState::Force);
  r.cell_can->force_bus_off(true);
  for (int k = 0; k < 20 && r.state() != app::CellState::Fault; ++k) r.substep();
  LONGS_EQUAL(static_cast<int>(Fault::CanBusOff), static_cast<int>(r.cell->faults().latched()));
  CHECK(r.state() == app::CellState::Fault);
  CHECK_TEXT(r.cell->loop_state().sm.fault_retracting, "the latched fault is 503: retract");
}
