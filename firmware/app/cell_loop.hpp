// One RSI cycle of the hybrid force/position cell (§3.2, eqs. 6-12), pure.
//
// Per cycle, in this order (docs/cell-loop.md):
//   1. the command of this cycle (enable, approach, retract, reset, tare, set F_ref) -> state machine;
//   2. the supervisor checks sensor, force, correction envelope, robot delay counter, step time;
//      a latching fault -> FAULT with its reaction (hold / retract);
//   3. conditions: APPROACH with force above the contact threshold -> FORCE; a retract that has
//      backed off far enough with a low force -> clear;
//   4. the motion along the force axis of the belt frame T, in mm per cycle:
//        APPROACH  press at approach_speed
//        FORCE     u = control::update(pid, F_ref ramped, F_n, u_limit = control::correction_limit(|e|))
//                  (the dual fuzzy PID along the belt normal, with the speed gain loop's limit: eq. 12)
//        RETRACT   back off at retract_speed (also FAULT while its reaction still retracts)
//        IDLE, FAULT holding: 0
//   5. the selection matrix S: only force-controlled axes carry a correction; the position-controlled
//      ones get 0 and the robot follows its planned path on them (eq. 6: x_n = S x_r + (I - S) x_p);
//   6. rotation of the belt-frame correction into the robot's correction frame
//        Base: R1 * d     Tool: R_tcp^T * R1 * d     Belt: d
//      with R1 the taught belt frame in base (GravityConfig::belt_abc_deg) and R_tcp the robot's
//      reported pose (RIst A, B, C);
//   7. per-cycle and total limits (rsi::limit_correction, the robot's POSCORR envelope).
// The output is the RELATIVE RKorr increment of this cycle and the stop flag (FAULT once its
// motion has ended: <Stop>1</Stop> ends the robot's sensor-guided motion).
//
// Sign convention: F_n = -press_direction * F_T[axis] is the pressing force (> 0 in contact);
// moving along press_direction on the force axis presses harder. With the default
// press_direction = -1 the belt frame's Z_T points out of the belt toward the blade.
#pragma once

#include <cstdint>

#include "firmware/app/cell_config.hpp"
#include "firmware/app/cell_state_machine.hpp"
#include "firmware/app/supervisor.hpp"
#include "firmware/common/types.hpp"
#include "firmware/control/fuzzy_pid.hpp"
#include "firmware/control/stiffness_estimator.hpp"
#include "firmware/faults/faults.hpp"
#include "firmware/rsi/correction_limiter.hpp"

namespace bf::app {

// What the cell derives once from a (validated) CellConfig.
struct CellModel {
  int axis = 2;                    // force-controlled axis of T (0..2)
  q16 press_sign = -q16::one();    // press_direction as q16
  q16 approach_step_mm{};          // approach_speed * cycle
  q16 retract_step_mm{};           // retract_speed * cycle
  q16 ramp_step_n{};               // f_ref_ramp * cycle
  Rot3 belt_in_base{};             // R1
  rsi::LimiterConfig limiter{};
  rsi::LimiterUnits limiter_units = rsi::to_units(rsi::LimiterConfig{});  // the same in wire units (what step() uses)
};

CellModel prepare(const CellConfig& c);

// The newest compensated contact force, in the belt frame, with its health.
struct ForceSample {
  Wrench6 belt{};
  SensorHealth health{};
};

struct CellInputs {
  ForceSample force{};
  Pose6 robot_pose{};             // RIst (mm, deg)
  bool robot_delay_present = false;
  std::uint32_t robot_delay = 0;  // <Delay D=..>
  Command command{};
  std::uint32_t last_step_us = 0; // duration of the previous step (for LoopOverrun)
};

struct CellOutputs {
  Pose6 rkorr{};                  // RELATIVE increment for this cycle, in the correction frame
  bool stop = false;
  CellState state = CellState::Idle;
  bool correcting = false;
  Fault fault = Fault::None;      // fault that decided this cycle (latching or counted), or None
  bool command_accepted = false;
  bool tare_requested = false;    // the Tare command was accepted: the sensor owner captures the bias
  q16 f_normal_n{};               // F_n used this cycle
  q16 f_ref_now_n{};              // ramped reference
  q16 step_belt_mm{};             // the motion along the force axis before S, rotation and limits
  q16 u_limit_mm{};               // speed gain loop's per-cycle limit (FORCE)
  control::FuzzyPidOutput pid{};  // FORCE: the controller's intermediates
  std::uint8_t limit_flags = 0;   // rsi::LimitFlag bits
};

// init() resets it field by field (no 4 KiB temporary on an MCU's stack): a new field goes there too.
struct CellLoopState {
  StateMachine sm{};
  control::FuzzyPidState pid{};
  control::StiffnessEstimatorState stiffness{};  // L_est and the gain schedule (APPROACH, FORCE)
  control::PassLearningState learn{};            // the learned feedforward (kept across passes)
  SupervisorState sup{};
  rsi::LimiterState limiter{};
  FaultLog faults{};
  q16 f_ref_target_n{};
  q16 f_ref_now_n{};
  q16 backed_off_mm{};            // RETRACT: distance moved since the force fell below the clear force
  bool total_clipped_last = false;
};

void init(const CellConfig& c, CellLoopState& s);
// A new RSI session (not the first; the robot's POSCORR total restarts at 0): the limiter's copy
// restarts with it. While correcting (APPROACH/FORCE/RETRACT) the robot has restarted (part of)
// its program under the cell: RsiSessionRestarted (Hold: FAULT, no further correction, <Stop>),
// never a silent continuation with the controller's old integral. Returns the fault raised (or None).
Fault restart_session(CellLoopState& s);

CellOutputs step(const CellConfig& c, const CellModel& m, CellLoopState& s, const CellInputs& in);

// Between packets: `cycles_missing` RSI cycles without a packet. While correcting beyond the
// configured limit -> RsiPacketsMissing (Hold). Returns the fault raised (or None).
Fault on_rsi_gap(const CellConfig& c, CellLoopState& s, std::uint32_t cycles_missing);

// Any module sharing s.faults (ATI driver, RSI link, parameter service) may latch a Hold/Retract
// fault; this puts the state machine into FAULT with that fault's reaction. step() calls it first;
// the integration calls it after polling the sensor. Returns true when it changed the state.
bool react_to_latch(CellLoopState& s);

// Test / operator API between cycles: applies a command now (the same rules as in step()).
bool command(const CellConfig& c, CellLoopState& s, const Command& cmd, bool* tare = nullptr);

}  // namespace bf::app
