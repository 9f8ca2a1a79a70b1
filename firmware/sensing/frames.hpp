// Rotations between the cell's frames, Q1.30.
//
// KUKA convention (RIst/RSol A, B, C in degrees): R = Rz(A) * Ry(B) * Rx(C), the orientation of the
// flange (or TCP) frame in the robot base frame: a vector v given in the flange frame is R * v in
// the base frame, a base vector w is R^T * w in the flange frame.
//
// Entries are Q1.30; products accumulate in 64 bits and round once per entry (fx::Accumulator),
// so a rotation built here is orthonormal to a few 1e-9 and a rotated Q15.16 vector carries its
// own rounding (half an LSB of q16) plus |v| * ~1e-8. Results saturate, never wrap.
#pragma once

#include <array>

#include "firmware/common/types.hpp"

namespace bf::sensing {

// Force (N), torque (N*m) or position (mm) triple, Q15.16.
using Vec3 = std::array<q16, 3>;

Rot3 rot_identity();
Rot3 rot_x(q16 deg);
Rot3 rot_y(q16 deg);
Rot3 rot_z(q16 deg);
// Rz(a) * Ry(b) * Rx(c): KUKA A, B, C.
Rot3 rot_from_kuka_abc(q16 a_deg, q16 b_deg, q16 c_deg);
inline Rot3 rot_from_pose(const Pose6& p) { return rot_from_kuka_abc(p.a, p.b, p.c); }

Rot3 mul(const Rot3& l, const Rot3& r);
Rot3 transpose(const Rot3& r);

// R * v and R^T * v. Inline: the per-cycle compensation applies four of them and the call, the
// result copy and the loop cost as much as the three multiply-accumulates per entry.
// |q16 raw| * |q30 raw| * 3 <= 2^31 * 2^30 * 3 < 2^63: the 64-bit sum cannot overflow.
inline Vec3 rot_apply(const Rot3& r, const Vec3& v) {
  Vec3 out;
  for (std::size_t i = 0; i < 3; ++i) {
    fx::Accumulator<16, 30> acc;
    for (std::size_t k = 0; k < 3; ++k) acc.add(v[k], r.m[i][k]);
    out[i] = acc.result();
  }
  return out;
}
inline Vec3 rot_apply_transposed(const Rot3& r, const Vec3& v) {
  Vec3 out;
  for (std::size_t i = 0; i < 3; ++i) {
    fx::Accumulator<16, 30> acc;
    for (std::size_t k = 0; k < 3; ++k) acc.add(v[k], r.m[k][i]);
    out[i] = acc.result();
  }
  return out;
}
// M * v for a Q15.16 matrix and a Q1.30 vector: Q15.16 (gravity_compensation's torque map).
inline Vec3 rot_apply(const std::array<Vec3, 3>& m, const std::array<q30, 3>& v) {
  Vec3 out;
  for (std::size_t i = 0; i < 3; ++i) {
    fx::Accumulator<16, 30> acc;
    for (std::size_t k = 0; k < 3; ++k) acc.add(m[i][k], v[k]);
    out[i] = acc.result();
  }
  return out;
}
// R * v for a Q1.30 vector (a lever arm in metres): Q1.30 result, one rounding per entry;
// |v| <= sqrt(3) keeps every entry of a rotated vector inside Q1.30's [-2, 2).
inline std::array<q30, 3> rot_apply(const Rot3& r, const std::array<q30, 3>& v) {
  std::array<q30, 3> out;
  for (std::size_t i = 0; i < 3; ++i) {
    fx::Accumulator<30, 30> acc;
    for (std::size_t k = 0; k < 3; ++k) acc.add(v[k], r.m[i][k]);
    out[i] = acc.result();
  }
  return out;
}

}  // namespace bf::sensing
