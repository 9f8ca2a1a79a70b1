// The cell's operating states and their explicit transition table (docs/cell-loop.md).
//
//   IDLE --approach (enabled)--> APPROACH --contact--> FORCE --retract / disable--> RETRACT --clear--> IDLE
//   APPROACH --retract / disable--> RETRACT
//   any active state --fault (Hold)--> FAULT (holding)   --fault (Retract)--> FAULT (retracting --clear--> holding)
//   FAULT (holding) --reset--> IDLE
// In FAULT a further Hold fault stops a running retract (e.g. the RSI link is gone: corrections no
// longer reach the robot); a further Retract fault changes nothing (the first latched one rules).
// A fault with a Retract reaction raised in IDLE latches FAULT holding: the cell is not correcting
// in IDLE, so it must not start moving the robot on its own.
//
// Every (state, event) pair not in the table is refused: the state does not change and the caller
// learns it (a command refused is not an error, but it is reported).
#pragma once

#include <array>
#include <cstdint>

namespace bf::app {

enum class CellState : std::uint8_t { Idle = 0, Approach = 1, Force = 2, Retract = 3, Fault = 4 };
inline constexpr std::size_t kCellStates = 5;

enum class CellEvent : std::uint8_t {
  EnableOn = 0,      // command: allow corrections
  EnableOff = 1,     // command: no corrections (from an active state: retract first)
  Approach = 2,      // command
  Retract = 3,       // command
  Reset = 4,         // command: leave FAULT once the fault motion has ended
  Tare = 5,          // command: capture the sensor bias; only when out of contact and still
  Contact = 6,       // condition: normal force above the contact threshold
  Clear = 7,         // condition: the retract motion has finished (force low, distance backed off)
  FaultHold = 8,     // supervisor: a latched fault whose reaction is Hold
  FaultRetract = 9,  // supervisor: a latched fault whose reaction is Retract
};
inline constexpr std::size_t kCellEvents = 10;

struct StateMachine {
  CellState state = CellState::Idle;
  bool enabled = false;
  bool fault_retracting = false;  // in FAULT: still backing away from the belt
};

struct TransitionResult {
  bool accepted = false;
  CellState from = CellState::Idle;
  CellState to = CellState::Idle;
};

// One row of the table. A guard restricts the row to `enabled` (Approach) or to a finished fault
// motion (Reset).
enum class Guard : std::uint8_t { None, Enabled, NotRetracting };
// What a row does to the flags besides changing the state.
enum class Effect : std::uint8_t { None, SetEnabled, ClearEnabled, FaultHold, FaultRetract, StopRetracting };

struct Transition {
  CellState from;
  CellEvent event;
  Guard guard;
  CellState to;
  Effect effect;
};

// The table itself (cell_state_machine.cpp); exposed so the tests and the docs can list it.
extern const std::array<Transition, 24> kTransitions;

// Applies one event. Pure: only `sm` changes, and only when a row matches.
TransitionResult dispatch(StateMachine& sm, CellEvent ev);

// True when the cell sends corrections in this state (APPROACH, FORCE, RETRACT, FAULT retracting).
constexpr bool correcting(const StateMachine& sm) {
  return sm.state == CellState::Approach || sm.state == CellState::Force || sm.state == CellState::Retract ||
         (sm.state == CellState::Fault && sm.fault_retracting);
}

// True when the cell moves away from the belt this cycle.
constexpr bool retracting(const StateMachine& sm) {
  return sm.state == CellState::Retract || (sm.state == CellState::Fault && sm.fault_retracting);
}

const char* to_string(CellState s);
const char* to_string(CellEvent e);

}  // namespace bf::app
