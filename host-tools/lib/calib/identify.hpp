// On-site identification of the 12 gravity-compensation parameters (paper section 2) from N >= 6
// static poses (docs/gravity-compensation.md, "Identification"): linear least squares in two
// stages, then (default) the joint weighted non-linear fit of joint_fit.hpp started from it.
//   forces:  F_i = R_i^T g_B + F0                  unknowns g_B (3), F0 (3)
//            -> g = |g_B|, phi = atan2(g_By, -g_Bz), varphi = atan2(-g_Bx, hypot(g_By, g_Bz))
//   torques: M_i = r x (R_i^T g_B) / 1000 + M0     unknowns r (3, mm), M0 (3)
// with R_i = R(A_i, B_i, C_i) * R_fs. The torque stage uses the fitted gravity (not F_i - F0) so the
// force noise does not enter its regressors. Both stages are solved by SVD on column-normalised
// design matrices; their condition numbers are reported and drive the advice. The joint fit adds
// standard deviations, next-pose suggestions and the outlier test on leave-one-out residuals.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "host-tools/lib/calib/gravity_model.hpp"
#include "host-tools/lib/calib/joint_fit.hpp"

namespace bf::calib {

// One static pose: where the robot held the flange and what the sensor read (averaged).
struct Sample {
  Eigen::Vector3d abc_deg = Eigen::Vector3d::Zero();  // RIst A, B, C
  Eigen::Vector3d xyz_mm = Eigen::Vector3d::Zero();   // RIst X, Y, Z (informational only)
  Vector6d wrench = Vector6d::Zero();                 // raw Fx, Fy, Fz (N), Tx, Ty, Tz (N*m)
  int line = 0;                                       // where it came from (CSV line), 0 if live
};

enum class FitMethod { Linear, Joint };
const char* fit_name(FitMethod m);  // "linear", "joint"

struct IdentifyOptions {
  FitMethod fit = FitMethod::Joint;
  Eigen::Vector3d sensor_abc_deg = Eigen::Vector3d::Zero();  // fixed R_fs (KUKA A, B, C)
  Eigen::Vector3d belt_abc_deg = Eigen::Vector3d::Zero();    // taught R1, for the belt-frame residual
  int min_poses = 6;
  double cond_warn = 8.0;          // above this (column-normalised) condition: advise more poses
  double min_spread_deg = 10.0;    // gravity directions closer than this (all pairs): refuse
  bool leave_one_out = true;       // also report prediction residuals on unseen poses (and test for outliers)
  // Joint fit: per-axis noise levels that weight its residuals; <= 0: estimated from the linear
  // fit's force and torque residuals (RMS over 3N - 6 degrees of freedom each).
  double force_sigma_n = 0;
  double torque_sigma_nm = 0;
  // A pose is an outlier when a component of its leave-one-out residual is farther than this many
  // robust sigmas (1.4826 x MAD of that block's leave-one-out residuals) from their median.
  double outlier_sigmas = 5.0;  // 4 flagged a pose in 9 of 200 clean simulated sets, 5 in none
  int suggest_poses = 3;           // joint fit: next poses suggested for the worst std dev (0: none)
  CandidateGrid candidates;        // where they are looked for
};

struct PoseOutlier {
  std::size_t index = 0;  // into the samples
  int line = 0;           // CSV line (0: live sample)
  double score = 0;       // largest |leave-one-out residual| in robust sigmas
  int component = 0;      // which one: 0..2 Fx..Fz, 3..5 Tx..Tz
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

  FitMethod fit = FitMethod::Joint;  // which fit produced `params`
  // Joint fit only (have_stddev): iterations, the noise levels used as weights (estimated or
  // given), sqrt(chi^2 / (6N - 12)), covariance scale^2 (J^T W J)^-1 and its std devs (theta order
  // of joint_fit.hpp: N, N*m, N, mm, deg).
  int iterations = 0;
  bool converged = false;
  NoiseLevels noise;
  bool noise_estimated = false;
  double residual_scale = 0;
  bool have_stddev = false;
  Matrix12d cov = Matrix12d::Zero();
  Vector12d stddev = Vector12d::Zero();
  int worst_param = -1;         // largest std dev relative to its tolerance (param_tolerance)
  double worst_relative = 0;
  std::vector<PoseSuggestion> next_poses;  // for worst_param
  // Leave-one-out outlier test (needs leave_one_out): each pose's score, and those beyond outlier_sigmas.
  std::vector<double> pose_score;
  double robust_sigma_f = 0, robust_sigma_t = 0;
  std::vector<PoseOutlier> outliers;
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
