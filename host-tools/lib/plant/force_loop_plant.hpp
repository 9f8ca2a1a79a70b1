// The force loop of the paper's §4.2 as a simulation model (host only, double precision).
//
//   correction u[k] (mm per cycle) --(delay: RSI transport, whole cycles)--> robot command
//   x_cmd += u (RELATIVE RKorr: the robot integrates)
//   robot position x: G_rs = 1/((T_r s + 1)(T_s s + 1))        (eq. 16)
//   contact force F = L_p * max(0, x - surface)                (stiffness of contact wheel + belt)
//   measured force F_m: G_d = 1/(T_d s + 1)                    (eq. 17: sensing + compensation lag)
// The lags are integrated exactly (zero-order hold) on a fine sub-step. docs/controller.md
// documents the default values and why they reproduce the paper's Fig. 8.
#pragma once

#include <cstddef>
#include <vector>

namespace bf::plant {

struct ForceLoopParams {
  double cycle_s = 0.004;       // control period (RSI cycle)
  double t_r = 0.0005;          // T_r: control algorithm lag (the paper: short enough to ignore)
  double t_s = 0.004;           // T_s: robot position loop, 4 ms (IPO_FAST) or 12 ms (IPO)
  double t_d = 0.004;           // T_d: sensing (1 kHz polling + filtering + compensation)
  double stiffness = 15.0;      // L_p, N/mm (rubber contact wheel + belt)
  int delay_cycles = 1;         // RSI: the correction sent in cycle k moves the robot from cycle k+1
  double substep_s = 0.0001;    // integration step
};

class ForceLoopPlant {
 public:
  explicit ForceLoopPlant(const ForceLoopParams& p);
  // Applies one cycle's correction (mm), integrates one cycle; returns the measured force (N).
  double step(double correction_mm);
  // Surface position (mm along the normal; positive = further into the belt means more force).
  void set_surface(double surface_mm) { surface_ = surface_mm; }
  double measured_force() const { return f_meas_; }
  double true_force() const { return f_true_; }
  double position() const { return x_; }
  double commanded() const { return x_cmd_; }
  // Starts at rest: robot at `position_mm`, force consistent with it.
  void reset(double position_mm = 0.0);

 private:
  ForceLoopParams p_;
  std::vector<double> pipeline_;
  std::size_t head_ = 0;
  double x_cmd_ = 0, x1_ = 0, x_ = 0, f_true_ = 0, f_meas_ = 0, surface_ = 0;
  double a_r_ = 0, a_s_ = 0, a_d_ = 0;
  int substeps_ = 1;
};

}  // namespace bf::plant
