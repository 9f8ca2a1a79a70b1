#include "host-tools/lib/plant/force_loop_plant.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bf::plant {

namespace {
// Zero-order-hold pole of a first-order lag T over dt (T = 0: no lag).
double zoh(double dt, double t) { return t > 0 ? std::exp(-dt / t) : 0.0; }
}  // namespace

ForceLoopPlant::ForceLoopPlant(const ForceLoopParams& p) : p_(p) {
  if (p.cycle_s <= 0 || p.substep_s <= 0 || p.stiffness <= 0 || p.delay_cycles < 0)
    throw std::invalid_argument("force loop plant: cycle, substep and stiffness must be > 0, delay >= 0");
  substeps_ = std::max(1, static_cast<int>(std::lround(p.cycle_s / p.substep_s)));
  const double dt = p.cycle_s / substeps_;
  a_r_ = zoh(dt, p.t_r);
  a_s_ = zoh(dt, p.t_s);
  a_d_ = zoh(dt, p.t_d);
  reset(0.0);
}

void ForceLoopPlant::reset(double position_mm) {
  pipeline_.assign(static_cast<std::size_t>(p_.delay_cycles), 0.0);
  head_ = 0;
  x_cmd_ = x1_ = x_ = position_mm;
  f_true_ = p_.stiffness * std::max(0.0, x_ - surface_);
  f_meas_ = f_true_;
}

double ForceLoopPlant::step(double correction_mm) {
  double applied = correction_mm;
  if (!pipeline_.empty()) {
    applied = pipeline_[head_];
    pipeline_[head_] = correction_mm;
    head_ = (head_ + 1) % pipeline_.size();
  }
  x_cmd_ += applied;
  for (int i = 0; i < substeps_; ++i) {
    x1_ = a_r_ * x1_ + (1 - a_r_) * x_cmd_;
    x_ = a_s_ * x_ + (1 - a_s_) * x1_;
    f_true_ = p_.stiffness * std::max(0.0, x_ - surface_);
    f_meas_ = a_d_ * f_meas_ + (1 - a_d_) * f_true_;
  }
  return f_meas_;
}

}  // namespace bf::plant
