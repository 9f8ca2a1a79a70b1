#include "host-tools/lib/calib/simulate.hpp"

#include <random>

namespace bf::calib {

GravityParams demo_params() {
  GravityParams p;
  p.f0 = {1.2, -0.8, 2.5};
  p.m0 = {0.05, -0.03, 0.02};
  p.weight_n = 45.0;
  p.cog_mm = {3.0, -2.0, 85.0};
  p.tilt_x_deg = 1.5;
  p.tilt_y_deg = -0.8;
  return p;
}

std::vector<Sample> simulate_samples(const GravityParams& truth, const SimOptions& opt) {
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double sigma_m = opt.noise_nm < 0 ? matched_torque_noise(opt.noise_n) : opt.noise_nm;
  std::vector<Sample> out;
  for (int i = 0; i < opt.poses; ++i) {
    Sample s;
    s.abc_deg = {opt.a_range_deg * u(rng), opt.b_range_deg * u(rng), opt.c_range_deg * u(rng)};
    s.xyz_mm = {1000.0 + 200.0 * u(rng), 300.0 * u(rng), 800.0 + 200.0 * u(rng)};
    s.wrench = predict_raw(truth, s.abc_deg);
    for (int k = 0; k < 3; ++k) s.wrench[k] += opt.noise_n * gauss(rng);
    for (int k = 3; k < 6; ++k) s.wrench[k] += sigma_m * gauss(rng);
    out.push_back(s);
  }
  return out;
}

}  // namespace bf::calib
