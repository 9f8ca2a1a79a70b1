// Everything the grinding cell is configured by, in one aggregate: the controller's configs, the
// cell's own fields (reference force, approach/retract, limits, selection matrix S of §3.2 eq. 6,
// correction frame) and the configs of the modules it wires (ATI driver, gravity compensation, RSI link).
//
// The CAN parameter service (firmware/params) binds its object dictionary to these field names:
// keep them stable. Units are in every name; all values are Q15.16 (q16) unless stated.
// default_cell_config() is the single source of the defaults; validate() lives in
// cell_config_check.hpp (it needs the stability check).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/control/defaults.hpp"
#include "firmware/control/fuzzy_pid.hpp"
#include "firmware/control/pass_learning.hpp"
#include "firmware/control/speed_gain.hpp"
#include "firmware/control/stiffness_estimator.hpp"
#include "firmware/fixed/fixed.hpp"
#include "firmware/rsi/rsi_link.hpp"
#include "firmware/sensing/ati_driver.hpp"
#include "firmware/sensing/gravity_compensation.hpp"

namespace bf::app {

using fx::q16;
using namespace fx::literals;

// The frame the robot's RSI correction (RKorr) is expressed in (RSI_ON / ST_CORR... parameter on
// the robot side). The controller works in the belt frame (Z_T = belt normal), so the cell rotates
// its correction into this frame before sending it.
enum class CorrectionFrame : std::uint8_t {
  Base = 0,  // robot BASE frame (KUKA default): correction rotated by R1 (belt frame in base)
  Tool = 1,  // robot TOOL frame: rotated by R1 and then by the inverse tool orientation (RIst A,B,C)
  Belt = 2,  // the robot's correction frame is set up to coincide with the belt frame: no rotation
};

// Index of each axis in Pose6 / RKorr order: X, Y, Z (mm), A, B, C (degrees).
inline constexpr std::size_t kAxes = 6;

struct CellConfig {
  // --- controller (firmware/control) ---
  control::FuzzyPidConfig pid = control::default_fuzzy_pid_config();
  control::SpeedGainConfig speed_gain = control::default_speed_gain_config();

  // --- reference force ---
  q16 f_ref_n = 15_q16;                // reference contact force F_rc (the paper's experiment: 15 N)
  q16 f_ref_ramp_n_per_s = 20_q16;     // how fast the reference is reached and changed
  q16 working_range_min_n = 0_q16;     // F_ref outside [min, max] is refused (ReferenceOutOfRange)
  q16 working_range_max_n = 30_q16;    // §4.1: 0-30 N is the grinding range

  // --- approach / contact / retract ---
  q16 contact_threshold_n = 2_q16;     // APPROACH -> FORCE when the normal force exceeds this
  q16 approach_speed_mm_s = 5_q16;     // toward the belt, along the belt normal
  q16 retract_speed_mm_s = 10_q16;     // away from the belt (also the fault reaction)
  q16 retract_clear_force_n = 1_q16;   // RETRACT ends once the force is below this ...
  q16 retract_clear_distance_mm = 2_q16;  // ... and the robot has backed off this far since then
  std::uint16_t contact_lost_cycles = 25;  // FORCE: below the threshold this many cycles counts ContactLost

  // --- safety limits ---
  q16 force_limit_n = 40_q16;          // |normal force| above this: ForceAboveLimit (retract)
  q16 max_step_mm = 0.5_q16;           // per-cycle translation increment limit (each axis)
  q16 max_step_deg = 0.1_q16;          // per-cycle rotation increment limit (each axis)
  q16 max_total_mm = 5_q16;            // total translation correction (KUKA POSCORR default +-5 mm)
  q16 max_total_deg = 5_q16;           // total rotation correction (POSCORR default +-5 deg)
  std::uint32_t force_max_age_us = 5000;   // a force sample older than this is not used
  std::uint32_t sensor_timeout_us = 20000; // no valid sample for this long: SensorTimeout (retract)
  std::uint16_t rsi_missing_limit_cycles = 5;  // no RSI packet for this many cycles: RsiPacketsMissing
  std::uint16_t rsi_late_limit = 10;       // robot's Delay counter rising by more than this: RsiLate
  std::uint32_t step_budget_us = 2000;     // one cell step slower than this counts LoopOverrun

  // --- hybrid force/position (§3.2) ---
  // Selection matrix S = diag(s): 1 = force-controlled, 0 = position-controlled (the robot follows
  // its planned path). Belt-frame order X_T, Y_T, Z_T, A_T, B_T, C_T; the paper: diag(0,0,1,0,0,0).
  // Exactly one translational axis may be force-controlled (the controller is scalar); rotational
  // entries must be 0 (no torque control): anything else is InvalidParameter.
  std::array<std::uint8_t, kAxes> selection{0, 0, 1, 0, 0, 0};
  CorrectionFrame correction_frame = CorrectionFrame::Base;
  // Direction (+1 / -1) along the force axis of the belt frame in which the blade moves to press
  // harder; the pressing force is F_n = -press_direction * F_T[axis]. Default -1: Z_T points out of
  // the belt toward the blade, the belt pushes the blade along +Z_T.
  std::int8_t press_direction = -1;
  std::uint32_t cycle_us = 4000;       // RSI cycle: 4000 (IPO_FAST) or 12000 (IPO); pid/speed_gain tc must match

  // --- stability check of the gains against the contact (eq. 21) ---
  q16 contact_stiffness_n_per_mm = 15_q16;  // L_p of rubber contact wheel + belt (docs/controller.md)
  // Required margin for check_stability and the delay-aware check: the largest gains FC1/FC2 can
  // reach at most (1 - m) of the critical ones. 0.1, not eq. 21's old 0.2: the delay-aware check is
  // the stricter one, and with 0.2 the shipped tables were refused at the 12 ms cycle (14 % margin
  // there, 26 % at 4 ms), a cycle the product supports.
  q16 stability_margin = 0.1_q16;
  // The loop around the controller, for the delay-aware margin (control/loop_margin.hpp): the
  // RSI transport delay, the robot's position lag T_s and the sensing lag T_d (docs/controller.md).
  std::uint8_t delay_cycles = 1;
  std::uint32_t robot_lag_us = 4000;
  std::uint32_t sensing_lag_us = 4000;
  // Online contact stiffness and the gain schedule K * (contact_stiffness / L_est)
  // (control/stiffness_estimator.hpp); contact_stiffness_n_per_mm is the nominal the gains are for.
  control::StiffnessEstimatorConfig stiffness{};
  // The learned feedforward along repeated passes (control/pass_learning.hpp); off by default.
  control::PassLearningConfig pass_learning{};

  // --- the other modules' configs (owned by them; the cell takes them at construction) ---
  sensing::ati::AtiDriverConfig ati{};  // ATI NETCANOEM driver (base ID, poll period, timeouts, tare)
  sensing::GravityConfig gravity{};     // gravity compensation; also R1, the belt frame in base (belt_abc_deg)
  rsi::LinkConfig rsi{};                // robot address, SENTYPE (robot.ipv4 must be set: 0 accepts nobody)
  // Commands from the robot program (<BfCmd> in the robot's packets, rsi/robot_command.hpp). Off by
  // default: a source of motion commands besides the PLC is something the integrator opts into at
  // commissioning (and saves); an existing cell whose PLC drives the phases never starts taking
  // them after a firmware update. Live, so the PLC can switch them off mid-pass.
  bool robot_commands_enabled = false;
};

constexpr CellConfig default_cell_config() { return CellConfig{}; }

// Operator / PLC commands (over CAN from the parameter service, or the test API).
enum class CommandKind : std::uint8_t {
  None = 0,
  Enable = 1,     // value != 0: allow corrections; value == 0: disable (only from IDLE / FAULT)
  Approach = 2,   // IDLE -> APPROACH
  Retract = 3,    // APPROACH / FORCE -> RETRACT
  Reset = 4,      // FAULT -> IDLE (clears the latch)
  Tare = 5,       // capture the sensor bias (only while out of contact: IDLE)
  SetForceRef = 6,  // value = new F_ref in N (refused outside the working range)
  ForgetPath = 7,   // discard the learnt feedforward (a new program or blade type): any state
};

struct Command {
  CommandKind kind = CommandKind::None;
  q16 value{};
};

}  // namespace bf::app
