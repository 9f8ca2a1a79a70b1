// The safety supervisor: turns what the cell observes each RSI cycle into numbered faults
// (faults.hpp) and the reaction the state machine must take. Pure: a Config, a State and the
// shared FaultLog.
//
// Checks, in this order (the first Hold/Retract one latches and decides the reaction, as FaultLog
// latches the first):
//   sensor timeout        no valid force sample for sensor_timeout_us      (active states only)
//   critical status       ATI status bit 1-7, 11 or 12 in the newest sample (active states only)
//   gage saturation       a raw gage at -32768 / +32767                     (active states only)
//   force above limit     |normal force| > force_limit_n                   (every state, fresh sample)
//   correction limit      the total correction hit its envelope while pressing (APPROACH, FORCE)
//   RSI late              the robot's Delay counter rose by more than rsi_late_limit since the
//                         cell left IDLE                                  (active states)
//   contact lost          FORCE and normal force below the contact threshold for
//                         contact_lost_cycles cycles: counted
//   loop overrun          the previous step took longer than step_budget_us: counted
// "Active" = APPROACH, FORCE, RETRACT. In FAULT only loop overruns are counted (the latch decided);
// in IDLE the cell sends no correction, so only the force limit is watched.
// RSI packets missing is checked between packets (check_rsi_gap), since a step only runs when a
// packet arrives.
#pragma once

#include <cstdint>

#include "firmware/app/cell_config.hpp"
#include "firmware/app/cell_state_machine.hpp"
#include "firmware/faults/faults.hpp"

namespace bf::app {

// ATI NETCANOEM status word (manual 9610-05-1030 Table 4.3): bits 1-7, 11, 12 make a sample
// untrustworthy.
inline constexpr std::uint16_t kAtiCriticalStatusMask = 0x18FE;

struct SensorHealth {
  bool valid = false;            // at least one sample since start
  std::uint32_t age_us = 0;      // age of the newest sample
  std::uint16_t status = 0;      // its ATI status word
  bool saturated = false;        // one of its raw gages at the i16 limit
};

struct SupervisorInputs {
  CellState state = CellState::Idle;
  SensorHealth sensor{};
  q16 normal_force_n{};            // compensated, along the force-controlled axis (pressing > 0)
  bool correction_limited = false; // the total correction envelope clipped this cycle's increment
  bool robot_delay_present = false;
  std::uint32_t robot_delay = 0;   // the robot's <Delay D=".."/> late-packet counter
  std::uint32_t last_step_us = 0;  // how long the previous cell step took
};

struct SupervisorState {
  bool delay_base_set = false;
  std::uint32_t delay_base = 0;
  std::uint16_t below_contact_cycles = 0;
};

struct Verdict {
  Reaction reaction = Reaction::Count;  // of the first latching fault this cycle, else Count
  Fault fault = Fault::None;            // the fault that decided the reaction (or the first counted)
};

// One cycle's supervision. Raises into `log`; returns the strongest reaction of this cycle.
Verdict supervise(const CellConfig& c, SupervisorState& s, FaultLog& log, const SupervisorInputs& in);

// Between packets: the cell has been correcting and no RSI packet came for `cycles_missing`
// cycles -> RsiPacketsMissing (Hold).
Verdict check_rsi_gap(const CellConfig& c, FaultLog& log, CellState state, std::uint32_t cycles_missing);

// A new RSI session (not the first) began in `state`: in APPROACH/FORCE/RETRACT the robot has
// restarted (part of) its program under the cell -> RsiSessionRestarted (Hold); in IDLE (the robot
// starts its program) and FAULT (latched already) it is silent.
Verdict check_new_session(FaultLog& log, CellState state);

// The event the state machine gets for a verdict (None when only counted).
bool fault_event(const Verdict& v, CellEvent& ev);

}  // namespace bf::app
