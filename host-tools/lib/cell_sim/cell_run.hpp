// One run of the simulated grinding cell: the firmware's cell loop (firmware/app/cell_loop:
// state machine, supervisor, dual fuzzy PID, speed gain loop, selection matrix, limits) and its
// contact-force perception (firmware/sensing/gravity_compensation) in lockstep with the process
// model (blade, contact, removal), a robot model (RSI relative corrections through the position
// loop lag and one cycle of transport delay) and a sensor model (contact wrench + tool gravity +
// zero drift + noise, in the sensor frame, then quantised as the ATI driver delivers it).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "firmware/app/cell_config.hpp"
#include "host-tools/lib/cell_sim/process_model.hpp"
#include "host-tools/lib/cell_sim/scenario.hpp"

namespace bf::cellsim {

struct ControllerChoice {
  std::string key;    // dual, fc1, traditional, pid_a, pid_b, pid (the scenario's pid_kp/ki/kd)
  std::string label;  // for tables and plots
  bool speed_gain = true;
};
// "PID Kp 0.2 Ki 0.24 Kd 0.1": the label of controller `pid` with these gains.
std::string pid_label(double kp, double ki, double kd);
// Scenario's controllers x speed-gain setting, in a stable order.
std::vector<ControllerChoice> controllers_of(const Scenario& sc);
// The cell configuration a controller choice runs with (the defaults plus the scenario).
app::CellConfig cell_config_for(const Scenario& sc, const ControllerChoice& c);

struct CycleRecord {
  double t, s_mm;
  int state;
  double f_ref, f_meas, f_true, correction_mm, u_limit_mm;
  double kp, ki, kd, dkp, dki, dkd, lambda_p, lambda_d;
  int fc2_on;
  int fault;
};

struct RunMetrics {
  double band_min = 0, band_max = 0;  // measured (compensated) normal force during the feed
  double true_min = 0, true_max = 0;  // true contact force during the feed
  double rms_error = 0, max_abs_error = 0;  // measured vs F_ref during the feed
  double overshoot_pct = 0;           // first contact: peak over F_ref before the feed starts
  double settle_s = -1;               // first contact -> |e| <= 5 % of F_ref for good
  double removal_mean_mm = 0, removal_expected_mm = 0;
  double removal_mean_error_pct = 0;  // |mean - expected| / expected (the paper's "average error")
  double removal_mad_pct = 0;         // mean |h(s) - expected| / expected along the pass
  double removal_min_mm = 0, removal_max_mm = 0;
  int late_packets = 0;               // replies the robot would count late (lockstep: step time > cycle)
  int fault_count = 0;
  std::string first_fault = "none";
  bool completed = false;             // the pass ran to its end and the cell retracted
  double sim_s = 0, wall_s = 0, cpu_s = 0;  // cpu: this thread's CPU time (robust to a loaded machine)
  double max_step_us = 0;             // slowest firmware step (host)
  // The feed's last second in FORCE (the settled end of the pass): mean measured force and the
  // firmware's reference at its end; window_s < 1 when the feed in FORCE was shorter.
  double last_second_mean_n = 0, last_second_ref_n = 0, last_second_window_s = 0;
};

// What the node answered to one SDO download the PLC sent (a scenario action, or the program's
// own enable / approach / retract).
struct ActionOutcome {
  double t_s = 0;              // cell time it was sent
  std::string origin;          // FILE:LINE of the scenario line, or "program"
  std::string what;            // "param_write cell.f_ref_n 20", "command retract"
  std::string address;         // "0x2200:00"
  bool accepted = false;
  std::uint32_t abort_code = 0;  // CiA 301 abort code when refused
  std::string abort_text;        // its meaning (params::host::describe)
};

struct RunResult {
  ControllerChoice controller;
  std::string mode = "lockstep";  // or "realtime" (beltforced as a process: no gains in the trace)
  std::vector<CycleRecord> trace;
  std::vector<std::pair<double, double>> removal;  // (s_mm, depth_mm)
  RunMetrics metrics;
  std::vector<ActionOutcome> actions;  // every scenario action, and any refused program command
  std::vector<double> pass_rms;        // RMS error of each pass (Scenario::passes; the last = metrics)
};

// Runs one controller; `config` replaces cell_config_for(sc, c) when given (tuning studies).
// The paper's Fig. 2 check: the firmware's compensated normal force with no contact over
// `samples` random poses (A, B, C uniform in +-range_deg around the grinding pose), with the
// scenario's sensor model. Returns {mean, variance} in N, N^2.
std::pair<double, double> rest_residual(const Scenario& sc, int samples, double range_deg);

RunResult run_cell(const Scenario& sc, const BladeProfile& profile, const ControllerChoice& c,
                   const app::CellConfig* config = nullptr);

}  // namespace bf::cellsim
