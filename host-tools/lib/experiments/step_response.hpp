// Step-response experiment of the paper's Fig. 8: the firmware's fixed-point controller in closed
// loop with the §4.2 plant (plant/force_loop_plant.hpp), from free space at F = 0 to F_ref.
#pragma once

#include <string>
#include <vector>

#include "firmware/control/fuzzy_pid.hpp"
#include "host-tools/lib/plant/force_loop_plant.hpp"

namespace bf::experiments {

struct StepTrace {
  std::vector<double> t, force, correction, kp, ki, kd;
  std::vector<int> fc2_on;
};

struct StepMetrics {
  double overshoot_pct = 0;   // (max F - F_ref) / F_ref
  double rise_s = -1;         // first time F >= 90 % F_ref
  double settling_s = -1;     // first time after which |F - F_ref| <= band for the rest of the run
  double iae = 0;             // integral of |e| dt, N*s
  int oscillations = 0;       // crossings of F_ref after the first
};

struct StepSetup {
  double f_ref = 15.0;
  double duration_s = 1.5;
  double settle_band = 0.02;  // fraction of F_ref
  double u_limit_mm = 100.0;  // per-cycle correction limit (generous: Fig. 8 is the linear loop)
  plant::ForceLoopParams plant{};
};

StepTrace run_step(const control::FuzzyPidConfig& cfg, const StepSetup& setup);
StepMetrics measure(const StepTrace& tr, const StepSetup& setup);

struct NamedController {
  std::string name;
  control::FuzzyPidConfig config;
};
// PID A and B of Fig. 8, FC1-only fuzzy PID, dual fuzzy PID (defaults).
std::vector<NamedController> fig8_controllers();

}  // namespace bf::experiments
