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

// sum_k a[k] * b[k] with one rounding, for a Q1.30 factor on either side: Q(A).(B) -> the other
// operand's format. Unrolled with the explicit SMULL/SMLAL of fx::detail (a loop over an asm
// statement stays a loop), 64-bit sum, rounding to nearest (ties away), saturation: the same value
// as fx::Accumulator.
template <int R, int A, int B>
[[gnu::always_inline]] inline fx::Fixed<R> dot3(const std::array<fx::Fixed<A>, 3>& a, const std::array<fx::Fixed<B>, 3>& b) {
  static_assert(A + B - 30 == R, "one operand is Q1.30");
  std::int64_t acc = fx::detail::mul64(a[0].raw(), b[0].raw());
  acc = fx::detail::mac64(acc, a[1].raw(), b[1].raw());
  acc = fx::detail::mac64(acc, a[2].raw(), b[2].raw());
  return fx::Fixed<R>::from_raw(fx::detail::sat32(fx::detail::shr_round(acc, 30)));
}

// R * v and R^T * v. Inline: the per-cycle compensation applies eight of them and the call, the
// result copy and the loop cost as much as the three multiply-accumulates per entry.
// |q16 raw| * |q30 raw| * 3 <= 2^31 * 2^30 * 3 < 2^63: the 64-bit sum cannot overflow.
[[gnu::always_inline]] inline Vec3 rot_apply(const Rot3& r, const Vec3& v) {
  return {dot3<16>(r.m[0], v), dot3<16>(r.m[1], v), dot3<16>(r.m[2], v)};
}
inline Vec3 rot_apply_transposed(const Rot3& r, const Vec3& v) {
  const auto col = [&](std::size_t i) { return std::array<q30, 3>{r.m[0][i], r.m[1][i], r.m[2][i]}; };
  return {dot3<16>(col(0), v), dot3<16>(col(1), v), dot3<16>(col(2), v)};
}
// M * v for a Q15.16 matrix and a Q1.30 vector: Q15.16 (gravity_compensation's torque map).
[[gnu::always_inline]] inline Vec3 rot_apply(const std::array<Vec3, 3>& m, const std::array<q30, 3>& v) {
  return {dot3<16>(m[0], v), dot3<16>(m[1], v), dot3<16>(m[2], v)};
}
// R * v for a Q1.30 vector (a lever arm in metres): Q1.30 result, one rounding per entry;
// |v| <= sqrt(3) keeps every entry of a rotated vector inside Q1.30's [-2, 2).
[[gnu::always_inline]] inline std::array<q30, 3> rot_apply(const Rot3& r, const std::array<q30, 3>& v) {
  return {dot3<30>(r.m[0], v), dot3<30>(r.m[1], v), dot3<30>(r.m[2], v)};
}

}  // namespace bf::sensing
