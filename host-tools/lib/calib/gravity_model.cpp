#include "host-tools/lib/calib/gravity_model.hpp"

#include <cmath>

namespace bf::calib {

Eigen::Matrix3d rot_kuka(double a_deg, double b_deg, double c_deg) {
  return (Eigen::AngleAxisd(a_deg * kDeg, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(b_deg * kDeg, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(c_deg * kDeg, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d gravity_in_base(double weight_n, double tilt_x_deg, double tilt_y_deg) {
  return Eigen::AngleAxisd(tilt_x_deg * kDeg, Eigen::Vector3d::UnitX()) *
         (Eigen::AngleAxisd(tilt_y_deg * kDeg, Eigen::Vector3d::UnitY()) * Eigen::Vector3d(0, 0, -weight_n));
}

void tilt_from_gravity(const Eigen::Vector3d& g, double& weight_n, double& tilt_x_deg, double& tilt_y_deg) {
  // g = (-w sin vp, w sin p cos vp, -w cos p cos vp)
  weight_n = g.norm();
  tilt_y_deg = std::atan2(-g.x(), std::hypot(g.y(), g.z())) / kDeg;
  tilt_x_deg = std::atan2(g.y(), -g.z()) / kDeg;
  if (tilt_x_deg <= -180.0) tilt_x_deg += 360.0;
}

Eigen::Matrix3d sensor_rotation(const GravityParams& p, const Eigen::Vector3d& flange_abc_deg) {
  return rot_kuka(flange_abc_deg) * rot_kuka(p.sensor_abc_deg);
}

Vector6d predict_raw(const GravityParams& p, const Eigen::Vector3d& flange_abc_deg) {
  const Eigen::Vector3d f = sensor_rotation(p, flange_abc_deg).transpose() *
                            gravity_in_base(p.weight_n, p.tilt_x_deg, p.tilt_y_deg);
  const Eigen::Vector3d t = p.cog_mm.cross(f) / 1000.0;
  Vector6d w;
  w << f + p.f0, t + p.m0;
  return w;
}

Vector6d compensate_sensor(const GravityParams& p, const Vector6d& raw, const Eigen::Vector3d& flange_abc_deg) {
  return raw - predict_raw(p, flange_abc_deg);
}

Vector6d compensate_belt(const GravityParams& p, const Vector6d& raw, const Eigen::Vector3d& flange_abc_deg) {
  const Vector6d s = compensate_sensor(p, raw, flange_abc_deg);
  const Eigen::Matrix3d to_belt = rot_kuka(p.belt_abc_deg).transpose() * sensor_rotation(p, flange_abc_deg);
  Vector6d t;
  t << to_belt * s.head<3>(), to_belt * s.tail<3>();
  return t;
}

sensing::GravityConfig to_config(const GravityParams& p) {
  sensing::GravityConfig c;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    c.zero[k] = q16::from_double(p.f0[i]);
    c.zero[k + 3] = q16::from_double(p.m0[i]);
    c.cog_mm[k] = q16::from_double(p.cog_mm[i]);
    c.sensor_abc_deg[k] = q16::from_double(p.sensor_abc_deg[i]);
    c.belt_abc_deg[k] = q16::from_double(p.belt_abc_deg[i]);
  }
  c.weight_n = q16::from_double(p.weight_n);
  c.base_tilt_x_deg = q16::from_double(p.tilt_x_deg);
  c.base_tilt_y_deg = q16::from_double(p.tilt_y_deg);
  return c;
}

}  // namespace bf::calib
