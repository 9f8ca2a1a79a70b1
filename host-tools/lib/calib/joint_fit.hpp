// Joint weighted non-linear least squares of the 12 gravity-compensation parameters (issue 14):
// forces and torques of every pose at once, each residual divided by its noise level, solved by
// Levenberg-Marquardt from the linear fit (docs/gravity-compensation.md, "Joint fit"). Also the
// parameter covariance, and the information a candidate pose would add (next-pose suggestions).
//
// Parameter vector theta (this order everywhere; units N, N*m, N, mm, deg):
//   f0x f0y f0z  m0x m0y m0z  g  x y z  phi varphi
// Model of pose i with sensor rotation R_i = R(A_i, B_i, C_i) * R_fs:
//   g_s = R_i^T Rx(phi) Ry(varphi) (0, 0, -g)
//   F_i = g_s + f0,   M_i = r x g_s / 1000 + m0
#pragma once

#include <vector>

#include "host-tools/lib/calib/gravity_model.hpp"

namespace bf::calib {

struct Sample;

constexpr int kParams = 12;
using Vector12d = Eigen::Matrix<double, kParams, 1>;
using Matrix12d = Eigen::Matrix<double, kParams, kParams>;
using Jacobian6 = Eigen::Matrix<double, 6, kParams>;

enum ParamIndex : int { kF0x, kF0y, kF0z, kM0x, kM0y, kM0z, kWeight, kCogX, kCogY, kCogZ, kTiltX, kTiltY };

const char* param_label(int i);  // "zero drift fx", ..., "base tilt varphi (about Y)"
const char* param_unit(int i);   // "N", "N*m", "mm", "deg"
// The accuracy requirement of each parameter (docs/gravity-compensation.md, "Accuracy"): 0.1 N,
// 0.005 N*m, 0.5 % of the weight, 1 mm, 0.2 deg. A standard deviation divided by it is the
// "relative" standard deviation the next-pose suggestion works on (relative to the value would
// be meaningless for parameters near zero: the drift, the tilt).
double param_tolerance(int i, const GravityParams& p);

Vector12d to_vector(const GravityParams& p);
// The identified part from theta, the fixed frames from `frames`.
GravityParams from_vector(const Vector12d& theta, const GravityParams& frames);
// The same gravity vector with weight >= 0, phi in (-180, 180], varphi in [-90, 90].
GravityParams canonical(const GravityParams& p);

// Raw wrench the model predicts for sensor rotation r_s, and its derivative by theta.
Vector6d predict_raw_r(const GravityParams& p, const Eigen::Matrix3d& r_s);
Jacobian6 predict_jacobian(const GravityParams& p, const Eigen::Matrix3d& r_s);

struct NoiseLevels {
  double force_n = 0;    // per-axis force sigma, N
  double torque_nm = 0;  // per-axis torque sigma, N*m
};

struct JointFitResult {
  GravityParams params;
  int iterations = 0;
  bool converged = false;
  double chi2 = 0;              // sum of squared weighted residuals at the solution
  int dof = 0;                  // 6 N - 12
  double scale = 0;             // sqrt(chi2 / dof): 1 when the noise levels are right
  Matrix12d info = Matrix12d::Zero();  // J^T W J (weights 1/sigma^2)
  Matrix12d cov = Matrix12d::Zero();   // scale^2 (J^T W J)^-1
  Vector12d stddev = Vector12d::Zero();
};

// Levenberg-Marquardt from `start` (the linear fit). rs[i]: sensor rotation of samples[i].
JointFitResult joint_fit(const std::vector<Sample>& samples, const std::vector<Eigen::Matrix3d>& rs,
                         const GravityParams& start, const NoiseLevels& noise, int max_iterations = 100);

struct PoseSuggestion {
  Eigen::Vector3d abc_deg = Eigen::Vector3d::Zero();  // flange A, B, C to teach next
  double stddev_after = 0;  // the target parameter's std dev with this (and the earlier suggestions) added
};

struct CandidateGrid {
  double a_range_deg = 180, b_range_deg = 75, c_range_deg = 180;  // A in +-a_range, ...
  double step_deg = 30;   // grid
  double refine_deg = 7.5;  // then a local search around the grid's best, halving the step down to this
};

// The `count` poses (greedy, each assuming the earlier ones added) within the grid's ranges that shrink the
// variance of parameter `target` most: information gain J_c^T W J_c of the candidate's model
// Jacobian at the fitted parameters, covariance updated by the Woodbury identity.
std::vector<PoseSuggestion> suggest_poses(const JointFitResult& fit, const Eigen::Matrix3d& r_fs, const NoiseLevels& noise,
                                          int target, int count, const CandidateGrid& grid = {});

}  // namespace bf::calib
