// The robot program of a simulated grinding pass and what it measures, shared by the lockstep
// and the real-time cell: enable, APPROACH, first contact (FORCE), dwell while F_ref ramps and
// settles, the feed along the profile, RETRACT at its end, done when the cell is back in IDLE.
// Per cycle the caller asks command() (what the PLC sends the coprocessor now), runs one cycle
// at s_mm()/b_deg(), and hands record() what it observed; finish() computes the run's metrics.
#pragma once

#include <vector>

#include "firmware/app/cell_loop.hpp"
#include "host-tools/lib/cell_sim/cell_run.hpp"

namespace bf::cellsim {

// What one cycle showed: the coprocessor's outputs as far as the mode can see them (lockstep: all
// of app::CellOutputs; real time: what its CAN telemetry reports) and the world's physics.
struct CycleObservation {
  app::CellState state = app::CellState::Idle;
  Fault fault = Fault::None;   // newly raised this cycle (lockstep) / the latched one (real time)
  double f_meas = 0;           // the coprocessor's compensated normal force, N
  double f_ref_now = 0;        // its ramped reference, N (real time: the scenario's F_ref once in FORCE)
  double f_true = 0;           // contact force incl. the process fluctuation, N
  double correction_mm = 0;    // correction applied along the force axis this cycle
  double u_limit_mm = 0;
  bool has_gains = false;      // kp..lambda_d, fc2_on valid
  double kp = 0, ki = 0, kd = 0, dkp = 0, dki = 0, dkd = 0, lambda_p = 0, lambda_d = 0;
  int fc2_on = 0;
  bool late = false;           // the robot counted this cycle's reply late
  double step_us = 0;
};

CycleObservation observe(const app::CellOutputs& out);  // lockstep: everything

class PassProgram {
 public:
  // `enable`: the program enables the cell first (a later pass of the same run finds it enabled).
  PassProgram(const Scenario& sc, const BladeProfile& profile, RunResult& res, bool enable = true);
  app::Command command();  // this cycle's command (None most cycles)
  double s_mm() const { return s_; }
  double b_deg() const;
  void record(const CycleObservation& c, ProcessModel& process);
  bool done() const { return phase_ == Phase::Done || t_ >= t_max_; }
  bool retracting() const { return phase_ == Phase::Retracting; }
  double t() const { return t_; }
  bool reached_force() const { return t_contact_ >= 0; }
  // Metrics after the run: RMS, overshoot, removal profile (wall and CPU time are the caller's).
  void finish(ProcessModel& process);

 private:
  enum class Phase { Start, Approaching, Dwell, Feed, Retracting, Done };
  Scenario sc_;
  const BladeProfile& profile_;
  RunResult& res_;
  Phase phase_ = Phase::Start;
  double s_ = 0, t_ = 0, t_contact_ = -1, peak_before_feed_ = 0, settle_candidate_ = -1, sum_sq_ = 0, t_max_ = 0, dt_ = 0;
  int n_feed_ = 0;
  struct FeedSample {
    double t, f_meas, f_ref;
  };
  std::vector<FeedSample> feed_force_;  // feed cycles in FORCE (the last second's figures)
  bool first_feed_ = true;
  bool enable_ = true;
};

}  // namespace bf::cellsim
