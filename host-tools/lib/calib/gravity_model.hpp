// Double-precision model of the gravity compensation (the reference for the fixed-point firmware
// in firmware/sensing/gravity_compensation.hpp, and the model the identification fits).
// Same frames and units as the firmware; docs/gravity-compensation.md derives them.
#pragma once

#include <cmath>

#include <Eigen/Dense>

#include "firmware/sensing/gravity_compensation.hpp"

namespace bf::calib {

using Vector6d = Eigen::Matrix<double, 6, 1>;

struct GravityParams {
  // The paper's 12 identified parameters.
  Eigen::Vector3d f0 = Eigen::Vector3d::Zero();      // zero drift + preload, N (sensor frame)
  Eigen::Vector3d m0 = Eigen::Vector3d::Zero();      // zero drift + preload, N*m
  double weight_n = 0.0;                             // g, N
  Eigen::Vector3d cog_mm = Eigen::Vector3d::Zero();  // (x, y, z) in the sensor frame, mm
  double tilt_x_deg = 0.0;                           // phi
  double tilt_y_deg = 0.0;                           // varphi
  // Fixed geometry (KUKA A, B, C in degrees), not identified.
  Eigen::Vector3d sensor_abc_deg = Eigen::Vector3d::Zero();  // sensor in the reported flange/TCP frame
  Eigen::Vector3d belt_abc_deg = Eigen::Vector3d::Zero();    // taught belt frame in the robot base
};

// Rz(a) Ry(b) Rx(c), degrees.
Eigen::Matrix3d rot_kuka(double a_deg, double b_deg, double c_deg);
inline Eigen::Matrix3d rot_kuka(const Eigen::Vector3d& abc) { return rot_kuka(abc[0], abc[1], abc[2]); }

inline constexpr double kDeg = M_PI / 180.0;

// The cross-product matrix: skew(v) * w == v.cross(w) (the torque model's regressor).
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// g_B = Rx(phi) Ry(varphi) (0, 0, -g).
Eigen::Vector3d gravity_in_base(double weight_n, double tilt_x_deg, double tilt_y_deg);
// Inverse: weight and the two tilt angles of a base gravity vector (phi in (-180, 180], varphi in [-90, 90]).
void tilt_from_gravity(const Eigen::Vector3d& g_base, double& weight_n, double& tilt_x_deg, double& tilt_y_deg);

// R_s = R(A, B, C) * R_fs for a flange pose.
Eigen::Matrix3d sensor_rotation(const GravityParams& p, const Eigen::Vector3d& flange_abc_deg);

// S_G + S_F_zero: what a sensor reads in this pose with no contact.
Vector6d predict_raw(const GravityParams& p, const Eigen::Vector3d& flange_abc_deg);

// Eq. 1 and eqs. 1-3 in double precision.
Vector6d compensate_sensor(const GravityParams& p, const Vector6d& raw, const Eigen::Vector3d& flange_abc_deg);
Vector6d compensate_belt(const GravityParams& p, const Vector6d& raw, const Eigen::Vector3d& flange_abc_deg);

// The firmware's configuration (Q15.16, rounded to nearest).
sensing::GravityConfig to_config(const GravityParams& p);

}  // namespace bf::calib
