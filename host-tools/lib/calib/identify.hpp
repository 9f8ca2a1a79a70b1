// On-site identification of the 12 gravity-compensation parameters (paper section 2) from N >= 6
// static poses: linear least squares in two stages (docs/gravity-compensation.md, "Identification").
//   forces:  F_i = R_i^T g_B + F0                  unknowns g_B (3), F0 (3)
//            -> g = |g_B|, phi = atan2(g_By, -g_Bz), varphi = atan2(-g_Bx, hypot(g_By, g_Bz))
//   torques: M_i = r x (R_i^T g_B) / 1000 + M0     unknowns r (3, mm), M0 (3)
// with R_i = R(A_i, B_i, C_i) * R_fs. The torque stage uses the fitted gravity (not F_i - F0) so the
// force noise does not enter its regressors. Both stages are solved by SVD on column-normalised
// design matrices; their condition numbers are reported and drive the advice.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "host-tools/lib/calib/gravity_model.hpp"

namespace bf::calib {

// One static pose: where the robot held the flange and what the sensor read (averaged).
struct Sample {
  Eigen::Vector3d abc_deg = Eigen::Vector3d::Zero();  // RIst A, B, C
  Eigen::Vector3d xyz_mm = Eigen::Vector3d::Zero();   // RIst X, Y, Z (informational only)
  Vector6d wrench = Vector6d::Zero();                 // raw Fx, Fy, Fz (N), Tx, Ty, Tz (N*m)
  int line = 0;                                       // where it came from (CSV line), 0 if live
};

struct IdentifyOptions {
  Eigen::Vector3d sensor_abc_deg = Eigen::Vector3d::Zero();  // fixed R_fs (KUKA A, B, C)
  Eigen::Vector3d belt_abc_deg = Eigen::Vector3d::Zero();    // taught R1, for the belt-frame residual
  int min_poses = 6;
  double cond_warn = 8.0;          // above this (column-normalised) condition: advise more poses
  double min_spread_deg = 10.0;    // gravity directions closer than this (all pairs): refuse
  bool leave_one_out = true;       // also report prediction residuals on unseen poses
};

struct Stats {
  double mean = 0, variance = 0, max_abs = 0;  // variance: unbiased (N - 1)
};
Stats stats_of(const std::vector<double>& v);

struct Identification {
  GravityParams params;
  std::array<Stats, 6> residual{};   // compensated S_F_c per axis on the calibration poses
  Stats belt_normal;                 // T_F_c z on the calibration poses: the paper's Fig. 2 figure
  Stats force_norm;                  // |force part of S_F_c|
  Stats loo_force_norm;              // same, each pose predicted by a fit without it (if run)
  Stats loo_belt_normal;
  bool loo_done = false;
  double cond_force = 0, cond_torque = 0;
  double spread_deg = 0;             // largest angle between two gravity directions (sensor frame)
  double cone_deg = 0;               // largest angle of a gravity direction from their mean
  // Sensor-frame axis to explore with new poses: the mean gravity direction when the poses stay in
  // a cone narrower than 45 deg, else the normal of the plane the gravity directions lie closest to.
  Eigen::Vector3d weak_axis = Eigen::Vector3d::Zero();
  bool well_conditioned = true;
  std::vector<std::string> advice;
};

// Throws std::invalid_argument with a message naming the problem (and the line) on degenerate
// input: too few poses, non-finite values, all poses alike, a rank-deficient pose set.
Identification identify(const std::vector<Sample>& samples, const IdentifyOptions& opt = {});

// Live collection for the device's parameter service (or a `--live` CLI): feed every
// (pose, wrench) reading; once the pose has held still for `window` readings and the wrench
// scatter is small, one averaged Sample is stored. The next sample needs the tool moved by at
// least `min_separation_deg`. Then call identify(collector.samples(), ...).
class StaticPoseCollector {
 public:
  struct Options {
    int window = 200;                   // readings averaged (0.2 s at the sensor's 1 kHz)
    double still_deg = 0.01;            // max orientation change inside the window
    double max_force_std_n = 0.5;       // max per-axis force scatter inside the window
    double min_separation_deg = 5.0;    // orientation change required between two samples
  };
  StaticPoseCollector() : StaticPoseCollector(Options{}) {}
  explicit StaticPoseCollector(const Options& o) : opt_(o) {}
  // Returns true when this reading completed a new sample.
  bool feed(const Eigen::Vector3d& abc_deg, const Vector6d& wrench);
  const std::vector<Sample>& samples() const { return samples_; }

 private:
  Options opt_;
  std::vector<Eigen::Vector3d> poses_;
  std::vector<Vector6d> wrenches_;
  std::vector<Sample> samples_;
};

}  // namespace bf::calib
