// Contact-force perception, paper section 2, eqs. 1-3, in fixed point.
//
// Model (docs/gravity-compensation.md has the derivation and the frame figure):
//   base tilt    R_tilt = Rx(phi) * Ry(varphi): the robot base's orientation relative to gravity
//                (the paper's installing angles phi, varphi; 0, 0 for a floor-mounted robot,
//                phi = 180 for a ceiling-mounted one). Gravity in the base frame:
//                g_B = R_tilt * (0, 0, -g) = (-g sin varphi, g sin phi cos varphi, -g cos phi cos varphi)
//                which is exactly the vector of eq. 2.
//   sensor       R_s = R(A, B, C) * R_fs: R(A, B, C) = Rz(A) Ry(B) Rx(C) is the robot's reported
//                flange orientation (RIst), R_fs the fixed, mechanical sensor-in-flange rotation.
//   tool load    S_G = (R_s^T g_B, r x R_s^T g_B / 1000): force in N, torque in N*m with the centre
//                of gravity r = (x, y, z) in mm in the sensor frame (N * mm / 1000 = N*m).
//   eq. 1        S_F_c = S_F - S_G - S_F_zero          (contact wrench, sensor frame)
//   eq. 3        T_F_c = R1^T * R_s * S_F_c            (contact wrench, taught belt frame T; forces
//                and torques are both turned into T's axes; torques stay about the sensor origin).
// The 12 identified parameters: S_F_zero (6), g, (x, y, z), phi, varphi (host-tools/lib/calib).
//
// Config/derived split: GravityConfig holds the parameters in engineering units; prepare() turns
// them once into a GravityModel (base gravity vector, fixed rotations, gravity and lever arm in the
// frames where they are constant) so the per-cycle work of compensate() is one KUKA rotation
// (3 sincos) and eight 3-vector rotations, no 3x3 product:
//   T_F_c = M (S_F - S_F_zero) - M S_G,   M = R1^T R(A, B, C) R_fs,
//   M S_G = (g_T, (M r) x g_T) with g_T = R1^T g_B constant (gravity is fixed in the base, and a
//   rotation preserves the cross product); M r = R1^T R(A, B, C) r_F with r_F = R_fs r constant, so
//   (M r) x g_T = G (R(A, B, C) r_F) with the constant G = -[g_T]x R1^T ([g]x w = g x w).
// The same quantity as eq. 3 applied to eq. 1's S_F_c; only the rounding differs (each vector is
// rounded to Q15.16 after R_fs, R(A, B, C) and R1^T: <= 1.5 LSB more than one rounding; G's
// entries are Q15.16 N, their rounding adds <= 1.5 LSB * |r| / 1 m to the torque).
#pragma once

#include <array>

#include "firmware/common/types.hpp"
#include "firmware/faults/faults.hpp"
#include "firmware/sensing/frames.hpp"

namespace bf::sensing {

struct GravityConfig {
  // --- identified (the paper's 12) ---
  Wrench6 zero{};           // S_F_zero: sensor zero drift + actuator preload; N and N*m, sensor frame
  q16 weight_n{};           // g: weight of everything beyond the sensor, N; [0, kMaxWeightN]
  Vec3 cog_mm{};            // (x, y, z): its centre of gravity in the sensor frame, mm; |each| <= kMaxCogMm
  q16 base_tilt_x_deg{};    // phi: base rotation about X relative to gravity, (-180, 180]
  q16 base_tilt_y_deg{};    // varphi: then about Y, [-90, 90]
  // --- fixed geometry (measured or taught, not identified) ---
  Vec3 sensor_abc_deg{};    // R_fs as KUKA A, B, C: sensor frame in the frame whose pose RIst reports
  Vec3 belt_abc_deg{};      // R1 as KUKA A, B, C: taught belt frame in the robot base frame
};

inline constexpr q16 kMaxWeightN = q16::lit(1000.0);
inline constexpr q16 kMaxCogMm = q16::lit(1000.0);  // also keeps r x g inside int64

// Fault::None, or Fault::InvalidParameter when a parameter is outside its documented range.
Fault validate(const GravityConfig& cfg);

struct GravityModel {
  Vec3 g_base{};      // g_B, N
  std::array<q30, 3> cog_m{};  // centre of gravity in metres, Q1.30: r x g is then N*m without a division
  Wrench6 zero{};
  Rot3 sensor_in_flange{};  // R_fs
  Rot3 belt_t{};            // R1^T
  Vec3 g_belt{};                     // g_T = R1^T g_B: the tool's weight in the belt frame, N (constant)
  std::array<q30, 3> cog_flange_m{};  // r_F = R_fs r: the centre of gravity in the flange frame, m (Q1.30)
  std::array<Vec3, 3> torque_map{};   // G = -[g_T]x R1^T, N (Q15.16): gravity torque in T = G R(A, B, C) r_F
};

// Derives the per-cycle model. Call validate() first: prepare() clamps nothing.
GravityModel prepare(const GravityConfig& cfg);

// R_s = R(A, B, C) * R_fs for the reported pose.
Rot3 sensor_rotation(const GravityModel& m, const Pose6& flange_pose);

// S_G: the tool's gravity wrench as the sensor sees it in this pose.
Wrench6 gravity_load(const GravityModel& m, const Rot3& sensor_rot);

// Eq. 1: S_F_c, the contact wrench in the sensor frame.
Wrench6 compensate_sensor(const GravityModel& m, const Wrench6& raw, const Rot3& sensor_rot);

// Eqs. 1-3: T_F_c, the contact wrench in the belt frame (hot path).
Wrench6 compensate(const GravityModel& m, const Wrench6& raw, const Pose6& flange_pose);

// Convenience form of the above taking the parameters directly (prepares on every call).
inline Wrench6 compensate(const GravityConfig& cfg, const Wrench6& raw, const Pose6& flange_pose) {
  return compensate(prepare(cfg), raw, flange_pose);
}

}  // namespace bf::sensing
