#include "firmware/app/cell_state_machine.hpp"

namespace bf::app {

namespace {
using S = CellState;
using E = CellEvent;
using G = Guard;
using X = Effect;
}  // namespace

const std::array<Transition, 24> kTransitions{{
    {S::Idle, E::EnableOn, G::None, S::Idle, X::SetEnabled},
    {S::Idle, E::EnableOff, G::None, S::Idle, X::ClearEnabled},
    {S::Idle, E::Approach, G::Enabled, S::Approach, X::None},
    {S::Idle, E::Tare, G::None, S::Idle, X::None},
    {S::Idle, E::FaultHold, G::None, S::Fault, X::FaultHold},
    {S::Idle, E::FaultRetract, G::None, S::Fault, X::FaultHold},  // not correcting: do not start moving

    {S::Approach, E::EnableOff, G::None, S::Retract, X::ClearEnabled},
    {S::Approach, E::Retract, G::None, S::Retract, X::None},
    {S::Approach, E::Contact, G::None, S::Force, X::None},
    {S::Approach, E::FaultHold, G::None, S::Fault, X::FaultHold},
    {S::Approach, E::FaultRetract, G::None, S::Fault, X::FaultRetract},

    {S::Force, E::EnableOff, G::None, S::Retract, X::ClearEnabled},
    {S::Force, E::Retract, G::None, S::Retract, X::None},
    {S::Force, E::FaultHold, G::None, S::Fault, X::FaultHold},
    {S::Force, E::FaultRetract, G::None, S::Fault, X::FaultRetract},

    {S::Retract, E::EnableOff, G::None, S::Retract, X::ClearEnabled},
    {S::Retract, E::Clear, G::None, S::Idle, X::None},
    {S::Retract, E::FaultHold, G::None, S::Fault, X::FaultHold},
    {S::Retract, E::FaultRetract, G::None, S::Fault, X::FaultRetract},

    {S::Fault, E::EnableOff, G::None, S::Fault, X::ClearEnabled},
    {S::Fault, E::Clear, G::None, S::Fault, X::StopRetracting},
    {S::Fault, E::Reset, G::NotRetracting, S::Idle, X::None},
    {S::Fault, E::FaultHold, G::None, S::Fault, X::FaultHold},
    {S::Fault, E::FaultRetract, G::None, S::Fault, X::None},
}};

TransitionResult dispatch(StateMachine& sm, CellEvent ev) {
  TransitionResult r{false, sm.state, sm.state};
  for (const Transition& t : kTransitions) {
    if (t.from != sm.state || t.event != ev) continue;
    if (t.guard == Guard::Enabled && !sm.enabled) return r;
    if (t.guard == Guard::NotRetracting && sm.fault_retracting) return r;
    switch (t.effect) {
      case Effect::None: break;
      case Effect::SetEnabled: sm.enabled = true; break;
      case Effect::ClearEnabled: sm.enabled = false; break;
      case Effect::FaultHold: sm.fault_retracting = false; break;
      case Effect::FaultRetract: sm.fault_retracting = true; break;
      case Effect::StopRetracting: sm.fault_retracting = false; break;
    }
    sm.state = t.to;
    if (sm.state != CellState::Fault) sm.fault_retracting = false;
    r.accepted = true;
    r.to = sm.state;
    return r;
  }
  return r;
}

const char* to_string(CellState s) {
  switch (s) {
    case CellState::Idle: return "IDLE";
    case CellState::Approach: return "APPROACH";
    case CellState::Force: return "FORCE";
    case CellState::Retract: return "RETRACT";
    case CellState::Fault: return "FAULT";
  }
  return "?";
}

const char* to_string(CellEvent e) {
  switch (e) {
    case CellEvent::EnableOn: return "enable_on";
    case CellEvent::EnableOff: return "enable_off";
    case CellEvent::Approach: return "approach";
    case CellEvent::Retract: return "retract";
    case CellEvent::Reset: return "reset";
    case CellEvent::Tare: return "tare";
    case CellEvent::Contact: return "contact";
    case CellEvent::Clear: return "clear";
    case CellEvent::FaultHold: return "fault_hold";
    case CellEvent::FaultRetract: return "fault_retract";
  }
  return "?";
}

}  // namespace bf::app
