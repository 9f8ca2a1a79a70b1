#include "firmware/app/cell_state_machine.hpp"

#include <array>
#include <cstdio>

#include <CppUTest/TestHarness.h>

using namespace bf::app;

namespace {
// The expected table, written independently of kTransitions: one string per state, one letter per
// event in CellEvent order (EnableOn, EnableOff, Approach, Retract, Reset, Tare, Contact, Clear,
// FaultHold, FaultRetract). Letters: I A F R X = next state (X = FAULT), '.' = refused.
constexpr std::array<const char*, kCellStates> kExpected{{
    "IIA..I..XX",  // IDLE      (Approach needs enabled; Retract faults latch FAULT holding)
    ".R.R..F.XX",  // APPROACH
    ".R.R....XX",  // FORCE
    ".R.....IXX",  // RETRACT
    ".X..I..XXX",  // FAULT     (Reset needs the fault motion finished)
}};

CellState letter_state(char c) {
  switch (c) {
    case 'I': return CellState::Idle;
    case 'A': return CellState::Approach;
    case 'F': return CellState::Force;
    case 'R': return CellState::Retract;
    default: return CellState::Fault;
  }
}

struct Expect {
  bool accepted;
  StateMachine after;
};

Expect expected(const StateMachine& before, CellEvent ev) {
  const char c = kExpected[static_cast<std::size_t>(before.state)][static_cast<std::size_t>(ev)];
  if (c == '.') return {false, before};
  if (ev == CellEvent::Approach && !before.enabled) return {false, before};
  if (ev == CellEvent::Reset && before.fault_retracting) return {false, before};
  StateMachine a = before;
  a.state = letter_state(c);
  if (ev == CellEvent::EnableOn) a.enabled = true;
  if (ev == CellEvent::EnableOff) a.enabled = false;
  if (a.state == CellState::Fault) {
    if (ev == CellEvent::FaultHold || ev == CellEvent::Clear) a.fault_retracting = false;
    // A Retract reaction starts a retract only from a state that was moving the robot.
    if (ev == CellEvent::FaultRetract && before.state != CellState::Idle && before.state != CellState::Fault)
      a.fault_retracting = true;
  } else {
    a.fault_retracting = false;
  }
  return {true, a};
}
}  // namespace

TEST_GROUP(CellStateMachine){};

// Every state x flag combination x event, 200 cases, against the independent table above.
TEST(CellStateMachine, EveryStateEventPairMatchesTheExpectedTable) {
  int cases = 0;
  for (std::size_t s = 0; s < kCellStates; ++s)
    for (int en = 0; en < 2; ++en)
      for (int rt = 0; rt < 2; ++rt)
        for (std::size_t e = 0; e < kCellEvents; ++e) {
          StateMachine sm{static_cast<CellState>(s), en != 0, rt != 0 && s == static_cast<std::size_t>(CellState::Fault)};
          const StateMachine before = sm;
          const auto ev = static_cast<CellEvent>(e);
          const TransitionResult r = dispatch(sm, ev);
          const Expect x = expected(before, ev);
          char msg[96];
          std::snprintf(msg, sizeof msg, "%s en=%d rt=%d + %s", to_string(before.state), en, rt, to_string(ev));
          CHECK_EQUAL_TEXT(x.accepted, r.accepted, msg);
          CHECK_TEXT(x.after.state == sm.state, msg);
          CHECK_EQUAL_TEXT(x.after.enabled, sm.enabled, msg);
          CHECK_EQUAL_TEXT(x.after.fault_retracting, sm.fault_retracting, msg);
          CHECK_TEXT(r.from == before.state && r.to == sm.state, msg);
          ++cases;
        }
  CHECK_EQUAL(200, cases);
}

TEST(CellStateMachine, TableHasNoDuplicateRows) {
  for (std::size_t i = 0; i < kTransitions.size(); ++i)
    for (std::size_t j = i + 1; j < kTransitions.size(); ++j)
      CHECK(!(kTransitions[i].from == kTransitions[j].from && kTransitions[i].event == kTransitions[j].event));
}

TEST(CellStateMachine, FullCycleIdleApproachForceRetractIdle) {
  StateMachine sm;
  CHECK(!dispatch(sm, CellEvent::Approach).accepted);  // not enabled yet
  CHECK(dispatch(sm, CellEvent::EnableOn).accepted);
  CHECK(dispatch(sm, CellEvent::Approach).accepted);
  CHECK(correcting(sm) && !retracting(sm));
  CHECK(dispatch(sm, CellEvent::Contact).accepted);
  CHECK(sm.state == CellState::Force);
  CHECK(dispatch(sm, CellEvent::Retract).accepted);
  CHECK(retracting(sm));
  CHECK(dispatch(sm, CellEvent::Clear).accepted);
  CHECK(sm.state == CellState::Idle && !correcting(sm));
  CHECK(sm.enabled);
}

TEST(CellStateMachine, FaultLatchesUntilRetractFinishedAndReset) {
  StateMachine sm{CellState::Force, true, false};
  CHECK(dispatch(sm, CellEvent::FaultRetract).accepted);
  CHECK(sm.state == CellState::Fault && retracting(sm) && correcting(sm));
  CHECK(!dispatch(sm, CellEvent::Reset).accepted);  // still moving away
  CHECK(!dispatch(sm, CellEvent::Approach).accepted);
  CHECK(dispatch(sm, CellEvent::Clear).accepted);
  CHECK(!correcting(sm));
  CHECK(dispatch(sm, CellEvent::Reset).accepted);
  CHECK(sm.state == CellState::Idle);
}

TEST(CellStateMachine, HoldFaultStopsARunningFaultRetract) {
  StateMachine sm{CellState::Fault, true, true};
  CHECK(dispatch(sm, CellEvent::FaultHold).accepted);
  CHECK(!sm.fault_retracting);
  CHECK(dispatch(sm, CellEvent::FaultRetract).accepted);  // latched already: no new motion
  CHECK(!sm.fault_retracting);
}
