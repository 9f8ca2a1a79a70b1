#include "host-tools/lib/calib/identify.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bf::calib {
namespace {

double angle_between_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) / kDeg;
}

std::string where(const Sample& s, std::size_t index) {
  std::ostringstream o;
  if (s.line > 0) o << "line " << s.line;
  else o << "sample " << index + 1;
  return o.str();
}

std::string axis_text(const Eigen::Vector3d& e) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(2);
  o << "(" << e.x() << ", " << e.y() << ", " << e.z() << ")";
  return o.str();
}

// A direction, printed with its largest component positive.
Eigen::Vector3d signed_axis(const Eigen::Vector3d& v) {
  Eigen::Vector3d e = v.normalized();
  Eigen::Index big = 0;
  e.cwiseAbs().maxCoeff(&big);
  return e[big] < 0 ? Eigen::Vector3d(-e) : e;
}

struct LsResult {
  Eigen::VectorXd x;
  double cond = 0;
  Eigen::VectorXd weakest;  // right singular vector of the smallest singular value (normalised columns)
};

// Column-normalised SVD least squares: the condition number then compares unknowns of different
// units (N, mm, N*m) fairly.
LsResult solve_ls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd scale = a.colwise().norm().transpose();
  for (Eigen::Index i = 0; i < scale.size(); ++i)
    if (scale[i] == 0.0) scale[i] = 1.0;
  const Eigen::MatrixXd an = a * scale.cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(an, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const auto& s = svd.singularValues();
  LsResult r;
  r.cond = s[s.size() - 1] > 0 ? s[0] / s[s.size() - 1] : INFINITY;
  r.weakest = svd.matrixV().col(s.size() - 1);
  r.x = svd.solve(b).cwiseQuotient(scale);
  return r;
}

struct Fit {
  GravityParams p;
  Eigen::Vector3d g_base;
  LsResult force, torque;
};

Fit fit(const std::vector<Sample>& samples, const std::vector<Eigen::Matrix3d>& rs, const IdentifyOptions& opt) {
  const auto n = static_cast<Eigen::Index>(samples.size());
  Eigen::MatrixXd a(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    a.block<3, 3>(3 * i, 0) = rs[k].transpose();
    a.block<3, 3>(3 * i, 3) = Eigen::Matrix3d::Identity();
    b.segment<3>(3 * i) = samples[k].wrench.head<3>();
  }
  Fit f;
  f.force = solve_ls(a, b);
  f.g_base = f.force.x.head<3>();
  f.p.f0 = f.force.x.tail<3>();
  tilt_from_gravity(f.g_base, f.p.weight_n, f.p.tilt_x_deg, f.p.tilt_y_deg);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Eigen::Vector3d g_s = rs[k].transpose() * f.g_base;
    a.block<3, 3>(3 * i, 0) = -skew(g_s) / 1000.0;  // r x g = -g x r
    b.segment<3>(3 * i) = samples[k].wrench.tail<3>();
  }
  f.torque = solve_ls(a, b);
  f.p.cog_mm = f.torque.x.head<3>();
  f.p.m0 = f.torque.x.tail<3>();
  f.p.sensor_abc_deg = opt.sensor_abc_deg;
  f.p.belt_abc_deg = opt.belt_abc_deg;
  return f;
}

void check_input(const std::vector<Sample>& samples, const IdentifyOptions& opt) {
  if (static_cast<int>(samples.size()) < opt.min_poses) {
    std::ostringstream o;
    o << "too few poses: " << samples.size() << " given, at least " << opt.min_poses
      << " static poses with different tool orientations are needed";
    throw std::invalid_argument(o.str());
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!samples[i].abc_deg.allFinite() || !samples[i].wrench.allFinite() || !samples[i].xyz_mm.allFinite())
      throw std::invalid_argument(where(samples[i], i) + ": value is not a finite number");
  }
}


// Per-axis noise of the linear fit: RMS of its force and torque residuals over 3N - 6 degrees of
// freedom each (floored so that noise-free data still give finite weights).
NoiseLevels linear_noise(const std::vector<Sample>& samples, const std::vector<Eigen::Matrix3d>& rs, const Fit& f) {
  double sf = 0, st = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3d g_s = rs[i].transpose() * f.g_base;
    sf += (samples[i].wrench.head<3>() - g_s - f.p.f0).squaredNorm();
    st += (samples[i].wrench.tail<3>() - f.p.cog_mm.cross(g_s) / 1000.0 - f.p.m0).squaredNorm();
  }
  const double dof = 3.0 * static_cast<double>(samples.size()) - 6.0;
  NoiseLevels nl;
  nl.force_n = std::fmax(std::sqrt(sf / dof), 1e-9);
  nl.torque_nm = std::fmax(std::sqrt(st / dof), 1e-11);
  return nl;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

// Each leave-one-out residual is first divided by its own spread relative to the noise,
// sqrt(1 + (J_i H_-i^-1 J_i^T)_kk) (J_i the pose's whitened model Jacobian, H_-i the information
// of the other poses): a pose far from the rest is predicted less well even when it is good.
// Then the robust scale of each block (forces, torques): 1.4826 x the median absolute deviation
// (the sigma of a normal sample, blind to a few wild values), floored at 1 uN / 0.01 uN*m (below
// any sensor's resolution: noise-free data flag nothing).
void flag_outliers(const std::vector<Sample>& samples, const std::vector<Eigen::Matrix3d>& rs, std::vector<Vector6d> pred,
                   const NoiseLevels& noise, const IdentifyOptions& opt, Identification& id) {
  Vector6d w;
  w << Eigen::Vector3d::Constant(1.0 / noise.force_n), Eigen::Vector3d::Constant(1.0 / noise.torque_nm);
  std::vector<Jacobian6> jac(samples.size());
  Matrix12d h = Matrix12d::Zero();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    jac[i] = w.asDiagonal() * predict_jacobian(id.params, rs[i]);
    h += jac[i].transpose() * jac[i];
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Matrix12d rest = h - jac[i].transpose() * jac[i];
    const Eigen::Matrix<double, 6, 6> q = jac[i] * rest.ldlt().solve(jac[i].transpose());
    for (int k = 0; k < 6; ++k) {
      const double f = std::sqrt(1.0 + std::fmax(q(k, k), 0.0));
      if (std::isfinite(f)) pred[i][k] /= f;
    }
  }
  double centre[2], sigma[2];
  for (int b = 0; b < 2; ++b) {
    std::vector<double> v;
    for (const auto& p : pred)
      for (int k = 0; k < 3; ++k) v.push_back(p[3 * b + k]);
    centre[b] = median(v);
    for (double& x : v) x = std::fabs(x - centre[b]);
    sigma[b] = std::fmax(1.4826 * median(v), b == 0 ? 1e-6 : 1e-8);
  }
  id.robust_sigma_f = sigma[0];
  id.robust_sigma_t = sigma[1];
  id.pose_score.assign(pred.size(), 0.0);
  for (std::size_t i = 0; i < pred.size(); ++i) {
    int worst = 0;
    for (int k = 0; k < 6; ++k) {
      const double z = std::fabs(pred[i][k] - centre[k / 3]) / sigma[k / 3];
      if (z > id.pose_score[i]) {
        id.pose_score[i] = z;
        worst = k;
      }
    }
    if (id.pose_score[i] > opt.outlier_sigmas) {
      PoseOutlier o;
      o.index = i;
      o.line = samples[i].line;
      o.score = id.pose_score[i];
      o.component = worst;
      id.outliers.push_back(o);
    }
  }
}

}  // namespace

const char* fit_name(FitMethod m) { return m == FitMethod::Linear ? "linear" : "joint"; }

Stats stats_of(const std::vector<double>& v) {
  Stats s;
  if (v.empty()) return s;
  for (double x : v) {
    s.mean += x;
    s.max_abs = std::max(s.max_abs, std::fabs(x));
  }
  s.mean /= static_cast<double>(v.size());
  if (v.size() > 1) {
    for (double x : v) s.variance += (x - s.mean) * (x - s.mean);
    s.variance /= static_cast<double>(v.size() - 1);
  }
  return s;
}

Identification identify(const std::vector<Sample>& samples, const IdentifyOptions& opt) {
  check_input(samples, opt);
  const std::size_t n = samples.size();
  std::vector<Eigen::Matrix3d> rs(n);
  const Eigen::Matrix3d r_fs = rot_kuka(opt.sensor_abc_deg);
  for (std::size_t i = 0; i < n; ++i) rs[i] = rot_kuka(samples[i].abc_deg) * r_fs;

  double max_turn = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) max_turn = std::max(max_turn, angle_between_deg(rs[i], rs[j]));
  if (max_turn < opt.min_spread_deg) {
    std::ostringstream o;
    o.precision(3);
    o << "all " << n << " poses are alike: no two tool orientations differ by more than " << max_turn
      << " deg (need " << opt.min_spread_deg << "); the tool weight cannot be told apart from the zero "
      << "drift. Teach poses with the tool tilted at least 30 deg about two different axes";
    throw std::invalid_argument(o.str());
  }

  Identification id;
  const Fit f = fit(samples, rs, opt);
  id.params = f.p;
  id.fit = opt.fit;
  id.cond_force = f.force.cond;
  id.cond_torque = f.torque.cond;
  // For the refusal message: the force-stage direction of no information, read off its F0 part
  // (sensor frame): the axis along which zero drift and weight are confounded.
  Eigen::Vector3d weak = f.force.weakest.tail<3>();
  if (weak.norm() < 1e-9) weak = f.force.weakest.head<3>();
  id.weak_axis = signed_axis(weak);

  if (!(f.force.cond < 1e6) || !(f.torque.cond < 1e6)) {
    std::ostringstream o;
    o << "degenerate pose set (condition " << f.force.cond << " forces, " << f.torque.cond
      << " torques): the gravity component along sensor axis " << axis_text(id.weak_axis) << " never changed"
      << ", so zero drift and weight along it cannot be separated. Add poses that point that sensor "
      << "axis down and up (tilt the tool about an axis perpendicular to it)";
    throw std::invalid_argument(o.str());
  }

  if (opt.fit == FitMethod::Joint) {
    id.noise = linear_noise(samples, rs, f);
    id.noise_estimated = !(opt.force_sigma_n > 0) || !(opt.torque_sigma_nm > 0);
    if (opt.force_sigma_n > 0) id.noise.force_n = opt.force_sigma_n;
    if (opt.torque_sigma_nm > 0) id.noise.torque_nm = opt.torque_sigma_nm;
    const JointFitResult j = joint_fit(samples, rs, f.p, id.noise);
    id.params = j.params;
    id.iterations = j.iterations;
    id.converged = j.converged;
    id.residual_scale = j.scale;
    id.cov = j.cov;
    id.stddev = j.stddev;
    id.have_stddev = j.dof > 0;
    if (id.have_stddev) {
      for (int k = 0; k < kParams; ++k) {
        const double rel = j.stddev[k] / param_tolerance(k, j.params);
        if (rel > id.worst_relative || id.worst_param < 0) {
          id.worst_relative = rel;
          id.worst_param = k;
        }
      }
      id.next_poses = suggest_poses(j, r_fs, id.noise, id.worst_param, opt.suggest_poses, opt.candidates);
    }
  }
  const GravityParams& p = id.params;

  // Fit quality on the calibration poses.
  std::array<std::vector<double>, 6> res;
  std::vector<double> belt, norm;
  Eigen::Vector3d ghat = gravity_in_base(p.weight_n, p.tilt_x_deg, p.tilt_y_deg).normalized();
  std::vector<Eigen::Vector3d> dirs(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vector6d c = compensate_sensor(p, samples[i].wrench, samples[i].abc_deg);
    for (int k = 0; k < 6; ++k) res[static_cast<std::size_t>(k)].push_back(c[k]);
    belt.push_back(compensate_belt(p, samples[i].wrench, samples[i].abc_deg)[2]);
    norm.push_back(c.head<3>().norm());
    dirs[i] = rs[i].transpose() * ghat;
  }
  for (std::size_t k = 0; k < 6; ++k) id.residual[k] = stats_of(res[k]);
  id.belt_normal = stats_of(belt);
  id.force_norm = stats_of(norm);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      id.spread_deg = std::max(id.spread_deg, std::acos(std::clamp(dirs[i].dot(dirs[j]), -1.0, 1.0)) / kDeg);

  if (opt.leave_one_out && n > static_cast<std::size_t>(opt.min_poses) && n <= 2000) {
    std::vector<double> loo_norm, loo_belt;
    std::vector<Vector6d> pred(n);  // each pose's residual under the parameters fitted without it
    std::vector<Sample> rest;
    std::vector<Eigen::Matrix3d> rest_r;
    for (std::size_t i = 0; i < n; ++i) {
      rest.clear();
      rest_r.clear();
      for (std::size_t j = 0; j < n; ++j)
        if (j != i) {
          rest.push_back(samples[j]);
          rest_r.push_back(rs[j]);
        }
      const GravityParams g =
          opt.fit == FitMethod::Joint ? joint_fit(rest, rest_r, p, id.noise, 30).params : fit(rest, rest_r, opt).p;
      pred[i] = compensate_sensor(g, samples[i].wrench, samples[i].abc_deg);
      loo_norm.push_back(pred[i].head<3>().norm());
      loo_belt.push_back(compensate_belt(g, samples[i].wrench, samples[i].abc_deg)[2]);
    }
    id.loo_force_norm = stats_of(loo_norm);
    id.loo_belt_normal = stats_of(loo_belt);
    id.loo_done = true;
    flag_outliers(samples, rs, pred, opt.fit == FitMethod::Joint ? id.noise : linear_noise(samples, rs, f), opt, id);
  }

  // Where gravity went in the sensor frame: the mean direction and how far the poses strayed from
  // it, and the plane the directions lie closest to (smallest eigenvalue of their scatter).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& d : dirs) mean += d;
  mean /= static_cast<double>(n);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& d : dirs) scatter += (d - mean) * (d - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter / static_cast<double>(n));
  const Eigen::Vector3d centre = mean.norm() > 1e-9 ? mean.normalized() : Eigen::Vector3d::UnitZ();
  for (const auto& d : dirs)
    id.cone_deg = std::max(id.cone_deg, std::acos(std::clamp(d.dot(centre), -1.0, 1.0)) / kDeg);
  id.weak_axis = signed_axis(id.cone_deg < 45.0 ? centre : Eigen::Vector3d(eig.eigenvectors().col(0)));

  std::ostringstream o;
  o.precision(3);
  if (id.cond_force > opt.cond_warn || id.cond_torque > opt.cond_warn) {
    id.well_conditioned = false;
    o << "pose set poorly conditioned (forces " << id.cond_force << ", torques " << id.cond_torque << ", advice above "
      << opt.cond_warn << "): ";
    if (id.cone_deg < 45.0)
      o << "gravity stayed within " << id.cone_deg << " deg of sensor direction " << axis_text(centre)
        << "; add poses that tilt the tool 60-90 deg away from it, about two perpendicular axes (ideally gravity "
           "along the sensor's +x, -x, +y, -y, +z, -z)";
    else
      o << "the gravity directions lie close to a plane normal to sensor axis " << axis_text(id.weak_axis)
        << "; add poses that point that sensor axis down and up (tilt the tool about an axis perpendicular to it)";
    id.advice.push_back(o.str());
    o.str("");
  }
  if (n < 12) {
    o << "only " << n << " poses: 12 or more well-spread poses lower the parameters' noise (as 1/sqrt(N))";
    id.advice.push_back(o.str());
  }
  return id;
}

bool StaticPoseCollector::feed(const Eigen::Vector3d& abc_deg, const Vector6d& wrench) {
  const Eigen::Matrix3d r = rot_kuka(abc_deg);
  if (!poses_.empty() && angle_between_deg(rot_kuka(poses_.front()), r) > opt_.still_deg) {
    poses_.clear();  // moved: restart the window here
    wrenches_.clear();
  }
  poses_.push_back(abc_deg);
  wrenches_.push_back(wrench);
  if (static_cast<int>(poses_.size()) < opt_.window) return false;

  Vector6d mean = Vector6d::Zero();
  for (const auto& w : wrenches_) mean += w;
  mean /= static_cast<double>(wrenches_.size());
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  for (const auto& w : wrenches_) var += (w - mean).head<3>().cwiseAbs2();
  var /= static_cast<double>(wrenches_.size() - 1);
  const bool quiet = var.maxCoeff() <= opt_.max_force_std_n * opt_.max_force_std_n;
  const bool new_pose =
      samples_.empty() || angle_between_deg(rot_kuka(samples_.back().abc_deg), r) >= opt_.min_separation_deg;
  Sample s;
  s.abc_deg = poses_.front();
  s.wrench = mean;
  poses_.clear();
  wrenches_.clear();
  if (!quiet || !new_pose) return false;
  samples_.push_back(s);
  return true;
}

}  // namespace bf::calib
