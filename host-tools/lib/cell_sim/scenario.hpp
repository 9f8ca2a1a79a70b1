// A cell-simulation scenario: what is ground, how, and with which controllers. Read from a
// `key = value` text file (docs/cell-simulation.md lists every key with its unit and default);
// unknown keys and bad values are refused with the file, line and key at fault.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace bf::cellsim {

// A timed write or command of the scenario (`param_write = T NAME VALUE`, `command = T WORD`):
// what the PLC sends the coprocessor's CANopen node at cell time T, as an SDO download. The name
// and value were converted by the host tool's parameter table (host-tools/lib/params/param_text),
// so `beltforce param set NAME VALUE` would send the very same bytes.
struct ScenarioAction {
  enum class Kind { Write, Command };
  Kind kind = Kind::Write;
  double t_s = 0;            // cell time: s since the program's first cycle
  std::string origin;        // FILE:LINE it came from
  std::string text;          // as written after the time ("cell.f_ref_n 20", "retract")
  std::string name;          // the entry's name (cmd.retract for a command)
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::vector<std::uint8_t> bytes;  // the download's data
  bool operator==(const ScenarioAction&) const = default;
};

struct Scenario {
  std::string name = "default";
  std::string profile_path;            // blade profile CSV (resolved relative to the scenario file)
  int cycle_ms = 4;                    // RSI cycle: 4 or 12
  double f_ref_n = 15.0;               // reference contact force
  double f_ref_ramp_n_s = 20.0;        // reference ramp after first contact
  double feed_speed_mm_s = 20.0;       // blade feed along the path
  double belt_speed_m_s = 20.0;        // abrasive belt surface speed
  double approach_gap_mm = 1.0;        // blade starts this far off the wheel
  double dwell_s = 1.0;                // in FORCE before the feed starts (force settles)
  // contact (docs/controller.md: the plant that reproduces Fig. 8)
  double stiffness_n_mm = 15.0;        // L_p of contact wheel + belt at the profile's scale 1
  double configured_stiffness_n_mm = 0;  // cell.contact_stiffness_n_per_mm the firmware is given (0: = stiffness_n_mm)
  double t_s_ms = 4.0;                 // robot position-loop lag
  double t_d_ms = 4.0;                 // sensing lag (beyond the firmware's own filter)
  int delay_cycles = 1;                // RSI transport delay
  // disturbances
  double deviation_mm = 0.2;           // blade manufacturing deviation from nominal (peak)
  double positioning_error_mm = 0.05;  // robot positioning error along the normal (peak)
  double sensor_noise_n = 0.1;         // white noise on each force channel (ATI Mini45 class)
  double residual_mean_n = -0.19;      // compensation residual at rest: the paper's Fig. 2 mean ...
  double residual_std_n = 0.42;        // ... and its slow spread (with the white noise: variance 0.19 N^2)
  double process_noise_n = 0.3;        // grinding force fluctuation (grit, belt joint), band-limited
  // tool and gravity (the sensor emulator adds these; the firmware compensates them)
  double tool_mass_kg = 0.85;          // blade + holder beyond the sensor
  double presentation_b_deg = 30.0;    // tool orientation B while grinding (the profile's slope adds to it)
  // removal (Preston-type, calibrated: removal_at_ref_mm at 15 N, 20 m/s belt, 20 mm/s feed)
  double removal_at_ref_mm = 0.0362;
  double contact_length_mm = 4.0;      // contact patch along the feed: removal averages force over it
  // limits the robot side must allow for this soft wheel (POSCORR)
  double max_total_correction_mm = 5.0; 
  // Realism (issue 13; docs/cell-simulation.md "Disturbances a grinding engineer expects"): every
  // default leaves the model above unchanged, bit for bit. A bench sweeps them like any other key.
  std::string fluctuation_at_sensor = "off";  // on: the grinding fluctuation is in the force the sensor measures
  double contact_exponent = 1.0;       // F = k * p_ref * (p / p_ref)^n, p_ref = F_ref / k (1 = the linear spring)
  double edge_ramp_mm = 0;             // cut-in / cut-off: contact area ramps over this length at each edge (0 = off)
  double edge_min_fraction = 0.3;      // ... from this fraction of the full contact area at the edge itself
  double belt_age_s = 0;               // belt contact time before this pass (pass k of a belt: k * pass contact time)
  double wear_tau_s = 0;               // time constant of the belt's wear curve, s of contact (0 = no wear)
  double wear_removal_loss = 0;        // fraction of the removal rate a worn belt has lost (curve's asymptote)
  double wear_stiffness_change = 0;    // fractional change of the contact stiffness at the asymptote (+ stiffer)
  double belt_length_mm = 2500;        // belt loop length: the joint passes every belt_length / belt speed
  double joint_impulse_n = 0;          // peak force of the belt joint passing the contact (0 = off)
  double joint_width_mm = 20;          // length of belt over which the joint acts (splice + contact)
  double belt_speed_drop_pct = 0;      // belt speed lost at the reference load (drive slip, 0 = off)
  double belt_speed_tau_ms = 150;      // the drive's speed response to a load change
  double stiffness_step_pct = 0;       // contact stiffness steps by this much (+ stiffer) ... (0 = off)
  double stiffness_step_at_mm = 30;    // ... from this path position on (a bench's "stiffness step" family)
  std::string servo = "off";           // robot servo beyond t_s_ms: off | first | second
  double servo_tau_ms = 8;             // first order: time constant
  double servo_wn_hz = 12;             // second order: natural frequency ...
  double servo_zeta = 0.7;             // ... and damping
  double servo_delay_ms = 0;           // pure delay of the servo response (first or second order)
  // The fixed-gain PID of controller `pid` (the firmware's FixedGain mode, speed gain as the
  // scenario's): any PID to hold the product against. Defaults: the traditional PID's gains.
  double pid_kp = 0.2, pid_ki = 0.24, pid_kd = 0.1;
  // Repeated passes over the same blade (issue 13 part 3 d): the same deviation, robot path error,
  // edges and profile each pass; the noise, the residual, the joint and the belt's wear go on in
  // time. A run's metrics, trace and removal are its last pass's (RunResult::pass_rms has each).
  int passes = 1;
  // The product's learned feedforward along the pass (control.pass_learning) on for every controller.
  std::string pass_learning = "off";  // on | off
  std::uint64_t seed = 1;
  std::vector<std::string> controllers{"dual", "fc1", "traditional", "pid_a", "pid_b"};
  std::string speed_gain = "on";       // on | off | both
  // firmware: runtime::CellRuntime (its CANopen node taking SDO commands) with the ATI driver on virtual CAN against the NETCANOEM emulator and the RSI
  // link against the KUKA emulator (the default); direct: the cell loop called directly (faster).
  std::string model = "firmware";
  // Who sends the program's enable/approach/retract: "plc" (SDO writes from a PLC port, the
  // default) or "robot" (the robot emulator's <BfCmd> in its RSI packets, as the shipped KRL
  // example sets it; rsi.commands_enabled saved on at commissioning; no PLC frame on the bus
  // unless the scenario has param_write/command lines). Firmware model only.
  std::string commands_from = "plc";
  // param_write / command lines in time order (equal times: file order). Lockstep firmware model only.
  std::vector<ScenarioAction> actions;
  // Equal scenarios give equal runs (the bench runs a family that repeats another once).
  bool operator==(const Scenario&) const = default;
};

struct ScenarioError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Parses a scenario file; throws ScenarioError("FILE:LINE: key 'x': message").
Scenario load_scenario(const std::string& path);
// Parses scenario text (for tests); `origin` names the source in messages.
Scenario parse_scenario(const std::string& text, const std::string& origin, const std::string& base_dir);

// The realism keys that are on, as one sentence for a run's summary ("" when all are off, so
// the shipped scenarios' summaries do not change).
std::string realism_summary(const Scenario& s);

// Refuses timed writes/commands where they cannot run (the direct model has no CANopen node);
// for command-line overrides of `model` after parsing. `origin` names the source in the message.
void check_actions_runnable(const Scenario& s, const std::string& origin);

}  // namespace bf::cellsim
