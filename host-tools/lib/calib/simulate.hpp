// Simulated calibration data from known parameters: random static poses, the double model's
// sensor reading, Gaussian noise. Seeded, deterministic (for tests and `beltforce calib --simulate`).
#pragma once

#include <cstdint>
#include <vector>

#include "host-tools/lib/calib/identify.hpp"

namespace bf::calib {

// Mini45 SI-290-10 range ratio, Tx/Fx = 10 N*m / 290 N: a torque noise "matching" a force noise
// scales with it (0.1 N -> 0.00345 N*m).
inline double matched_torque_noise(double force_noise_n) { return force_noise_n * 10.0 / 290.0; }

struct SimOptions {
  int poses = 20;
  double noise_n = 0.1;      // force noise sigma per axis, N
  double noise_nm = -1.0;    // torque noise sigma per axis, N*m; < 0: matched_torque_noise(noise_n)
  std::uint64_t seed = 1;
  double a_range_deg = 180;  // A uniform in +-a_range
  double b_range_deg = 75;   // B uniform in +-b_range
  double c_range_deg = 180;  // C uniform in +-c_range
};

// A 4.6 kg blade holder: the parameters the tests and the demo CSV use (docs/gravity-compensation.md).
GravityParams demo_params();

std::vector<Sample> simulate_samples(const GravityParams& truth, const SimOptions& opt);

}  // namespace bf::calib
