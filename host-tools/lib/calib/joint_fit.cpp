#include "host-tools/lib/calib/joint_fit.hpp"

#include <cmath>

#include "host-tools/lib/calib/identify.hpp"

namespace bf::calib {
namespace {

// Whitened residuals (measured - predicted) / sigma of all poses, and optionally the whitened
// Jacobian of the prediction. Returns the sum of squares.
double evaluate(const std::vector<Sample>& samples, const std::vector<Eigen::Matrix3d>& rs, const GravityParams& p,
                const NoiseLevels& noise, Eigen::VectorXd& r, Eigen::MatrixXd* jac) {
  const auto n = static_cast<Eigen::Index>(samples.size());
  r.resize(6 * n);
  if (jac) jac->resize(6 * n, kParams);
  Vector6d w;
  w << Eigen::Vector3d::Constant(1.0 / noise.force_n), Eigen::Vector3d::Constant(1.0 / noise.torque_nm);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    r.segment<6>(6 * i) = (samples[k].wrench - predict_raw_r(p, rs[k])).cwiseProduct(w);
    if (jac) jac->block<6, kParams>(6 * i, 0) = w.asDiagonal() * predict_jacobian(p, rs[k]);
  }
  return r.squaredNorm();
}

}  // namespace

const char* param_label(int i) {
  static const char* const names[kParams] = {
      "zero drift fx", "zero drift fy", "zero drift fz",       "zero drift mx",           "zero drift my",
      "zero drift mz", "tool weight g", "centre of gravity x", "centre of gravity y",     "centre of gravity z",
      "base tilt phi (about X)", "base tilt varphi (about Y)"};
  return i >= 0 && i < kParams ? names[i] : "?";
}

const char* param_unit(int i) {
  if (i < 3) return "N";
  if (i < 6) return "N*m";
  if (i == kWeight) return "N";
  if (i < kTiltX) return "mm";
  return "deg";
}

double param_tolerance(int i, const GravityParams& p) {
  if (i < 3) return 0.1;
  if (i < 6) return 0.005;
  if (i == kWeight) return std::fmax(0.005 * p.weight_n, 1e-3);
  if (i < kTiltX) return 1.0;
  return 0.2;
}

Vector12d to_vector(const GravityParams& p) {
  Vector12d t;
  t << p.f0, p.m0, p.weight_n, p.cog_mm, p.tilt_x_deg, p.tilt_y_deg;
  return t;
}

GravityParams from_vector(const Vector12d& t, const GravityParams& frames) {
  GravityParams p = frames;
  p.f0 = t.segment<3>(0);
  p.m0 = t.segment<3>(3);
  p.weight_n = t[kWeight];
  p.cog_mm = t.segment<3>(kCogX);
  p.tilt_x_deg = t[kTiltX];
  p.tilt_y_deg = t[kTiltY];
  return p;
}

GravityParams canonical(const GravityParams& p) {
  GravityParams c = p;
  tilt_from_gravity(gravity_in_base(p.weight_n, p.tilt_x_deg, p.tilt_y_deg), c.weight_n, c.tilt_x_deg, c.tilt_y_deg);
  return c;
}

Vector6d predict_raw_r(const GravityParams& p, const Eigen::Matrix3d& r_s) {
  const Eigen::Vector3d g_s = r_s.transpose() * gravity_in_base(p.weight_n, p.tilt_x_deg, p.tilt_y_deg);
  Vector6d w;
  w << g_s + p.f0, p.cog_mm.cross(g_s) / 1000.0 + p.m0;
  return w;
}

Jacobian6 predict_jacobian(const GravityParams& p, const Eigen::Matrix3d& r_s) {
  // g_B = (-g sin vp, g sin ph cos vp, -g cos ph cos vp), angles in degrees.
  const double g = p.weight_n, ph = p.tilt_x_deg * kDeg, vp = p.tilt_y_deg * kDeg;
  const double sph = std::sin(ph), cph = std::cos(ph), svp = std::sin(vp), cvp = std::cos(vp);
  Eigen::Matrix3d dgb;  // columns: d g_B / d(g, phi, varphi)
  dgb.col(0) << -svp, sph * cvp, -cph * cvp;
  dgb.col(1) << 0.0, g * cph * cvp * kDeg, g * sph * cvp * kDeg;
  dgb.col(2) << -g * cvp * kDeg, -g * sph * svp * kDeg, g * cph * svp * kDeg;
  const Eigen::Vector3d g_s = r_s.transpose() * gravity_in_base(g, p.tilt_x_deg, p.tilt_y_deg);
  const Eigen::Matrix3d dgs = r_s.transpose() * dgb;  // d g_s / d(g, phi, varphi)
  Jacobian6 j = Jacobian6::Zero();
  j.block<3, 3>(0, kF0x) = Eigen::Matrix3d::Identity();
  j.block<3, 3>(3, kM0x) = Eigen::Matrix3d::Identity();
  j.block<3, 1>(0, kWeight) = dgs.col(0);
  j.block<3, 2>(0, kTiltX) = dgs.rightCols<2>();
  const Eigen::Matrix3d dms = skew(p.cog_mm) * dgs / 1000.0;  // r x dg_s
  j.block<3, 1>(3, kWeight) = dms.col(0);
  j.block<3, 2>(3, kTiltX) = dms.rightCols<2>();
  j.block<3, 3>(3, kCogX) = -skew(g_s) / 1000.0;  // r x g = -g x r
  return j;
}

JointFitResult joint_fit(const std::vector<Sample>& samples, const std::vector<Eigen::Matrix3d>& rs,
                         const GravityParams& start, const NoiseLevels& noise, int max_iterations) {
  JointFitResult out;
  Vector12d theta = to_vector(start);
  Eigen::VectorXd r, rc;
  Eigen::MatrixXd jac;
  double cost = evaluate(samples, rs, start, noise, r, &jac);
  double lambda = 1e-4;
  int it = 0;
  for (; it < max_iterations; ++it) {
    const Matrix12d h = jac.transpose() * jac;
    const Vector12d grad = jac.transpose() * r;
    Vector12d d = h.diagonal();
    const double dmax = d.maxCoeff();
    for (int k = 0; k < kParams; ++k) d[k] = std::fmax(d[k], 1e-12 * dmax);
    bool accepted = false;
    while (!accepted && lambda < 1e12) {
      const Matrix12d a = h + Matrix12d(lambda * d.asDiagonal());
      const Vector12d step = a.ldlt().solve(grad);
      const Vector12d cand = theta + step;
      const double cost_c = evaluate(samples, rs, from_vector(cand, start), noise, rc, nullptr);
      if (std::isfinite(cost_c) && cost_c <= cost) {
        // Converged when the step is tiny in standard deviations (chi^2 units) or no longer lowers
        // the cost but by rounding (noise-free data: the linear fit is already exact).
        const double gain = step.dot(h * step);
        const bool flat = cost - cost_c <= 1e-10 * cost && lambda <= 1e-2;
        theta = cand;
        cost = evaluate(samples, rs, from_vector(theta, start), noise, r, &jac);
        lambda = std::fmax(lambda / 10.0, 1e-12);
        accepted = true;
        if (gain < 1e-10 * std::fmax(1.0, cost) || flat) out.converged = true;
      } else {
        lambda *= 10.0;
      }
    }
    if (!accepted) out.converged = true;  // no step lowers the cost any more: at the minimum to rounding
    if (out.converged) break;
  }
  out.iterations = it + (out.converged ? 1 : 0);
  out.params = from_vector(theta, start);
  out.chi2 = cost;
  out.dof = 6 * static_cast<int>(samples.size()) - kParams;
  out.scale = out.dof > 0 ? std::sqrt(cost / out.dof) : 0.0;
  out.info = jac.transpose() * jac;
  out.cov = out.scale * out.scale * out.info.ldlt().solve(Matrix12d::Identity());
  for (int k = 0; k < kParams; ++k) out.stddev[k] = std::sqrt(std::fmax(out.cov(k, k), 0.0));
  // Angles and weight in their canonical ranges (the covariance is unchanged by a 360 deg wrap; a
  // flip through varphi = +-90 would only change signs of correlations, not the std devs).
  out.params = canonical(out.params);
  return out;
}

std::vector<PoseSuggestion> suggest_poses(const JointFitResult& fit, const Eigen::Matrix3d& r_fs, const NoiseLevels& noise,
                                          int target, int count, const CandidateGrid& grid) {
  std::vector<PoseSuggestion> out;
  if (target < 0 || target >= kParams || count <= 0 || !(grid.step_deg > 0) || !(fit.scale > 0)) return out;
  auto axis = [&](double range, bool turn) {
    std::vector<double> v;
    const double lo = turn && range >= 180.0 ? -180.0 : -range;
    const double hi = turn && range >= 180.0 ? 180.0 - grid.step_deg / 2 : range + 1e-9;
    for (double x = lo; x <= hi; x += grid.step_deg) v.push_back(x);
    return v;
  };
  const auto as = axis(grid.a_range_deg, true), bs = axis(grid.b_range_deg, false), cs = axis(grid.c_range_deg, true);
  if (as.empty() || bs.empty() || cs.empty()) return out;
  Vector6d w;
  w << Eigen::Vector3d::Constant(1.0 / noise.force_n), Eigen::Vector3d::Constant(1.0 / noise.torque_nm);
  const double s2 = fit.scale * fit.scale;
  Matrix12d cov = fit.cov;
  auto jacobian = [&](const Eigen::Vector3d& abc) -> Jacobian6 {
    return w.asDiagonal() * predict_jacobian(fit.params, rot_kuka(abc) * r_fs);
  };
  // Var'(t) = Var(t) - u^T S^-1 u, u = J_c C e_t, S = s^2 I + J_c C J_c^T (Woodbury).
  auto gain = [&](const Jacobian6& j) {
    const Eigen::Matrix<double, 6, 6> s = s2 * Eigen::Matrix<double, 6, 6>::Identity() + j * cov * j.transpose();
    const Vector6d u = j * cov.col(target);
    return u.dot(s.llt().solve(u));
  };
  auto inside = [&](const Eigen::Vector3d& abc) {
    return std::fabs(abc[0]) <= std::fmax(grid.a_range_deg, 0.0) + 1e-9 && std::fabs(abc[1]) <= grid.b_range_deg + 1e-9 &&
           std::fabs(abc[2]) <= std::fmax(grid.c_range_deg, 0.0) + 1e-9;
  };
  std::vector<Eigen::Vector3d> abc;
  std::vector<Jacobian6> jc;
  for (double a : as)
    for (double b : bs)
      for (double c : cs) {
        abc.emplace_back(a, b, c);
        jc.push_back(jacobian(abc.back()));
      }
  for (int round = 0; round < count; ++round) {
    // The grid, then a local search around its best point down to grid.refine_deg.
    double best = -1;
    Eigen::Vector3d at = abc.front();
    for (std::size_t k = 0; k < jc.size(); ++k) {
      const double g = gain(jc[k]);
      if (g > best) {
        best = g;
        at = abc[k];
      }
    }
    for (double step = grid.step_deg / 2; step >= grid.refine_deg - 1e-9; step /= 2) {
      for (int moves = 0; moves < 20; ++moves) {
        Eigen::Vector3d next = at;
        for (int da = -1; da <= 1; ++da)
          for (int db = -1; db <= 1; ++db)
            for (int dc = -1; dc <= 1; ++dc) {
              const Eigen::Vector3d c = at + step * Eigen::Vector3d(da, db, dc);
              if ((da == 0 && db == 0 && dc == 0) || !inside(c)) continue;
              const double g = gain(jacobian(c));
              if (g > best) {
                best = g;
                next = c;
              }
            }
        if (next == at) break;
        at = next;
      }
    }
    const Jacobian6 j = jacobian(at);
    const Eigen::Matrix<double, 6, kParams> jcc = j * cov;
    const Eigen::Matrix<double, 6, 6> s = s2 * Eigen::Matrix<double, 6, 6>::Identity() + jcc * j.transpose();
    cov -= jcc.transpose() * s.llt().solve(jcc);
    PoseSuggestion ps;
    ps.abc_deg = at;
    ps.stddev_after = std::sqrt(std::fmax(cov(target, target), 0.0));
    out.push_back(ps);
  }
  return out;
}

}  // namespace bf::calib
