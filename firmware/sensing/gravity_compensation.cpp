#include "firmware/sensing/gravity_compensation.hpp"

#include <cstdint>

#include "firmware/fixed/trig.hpp"

namespace bf::sensing {
namespace {

using fx::detail::div_round;
using fx::detail::sat32;

Wrench6 join(const Vec3& f, const Vec3& t) { return Wrench6{{f[0], f[1], f[2], t[0], t[1], t[2]}}; }

// r_a * f_b - r_c * f_d in N*m: r in metres (Q1.30), f in N (Q15.16); one 64-bit accumulation,
// one rounding, no division (the mm -> m scaling happened once in prepare()).
q16 cross_term_nm(q30 r_a, q16 f_b, q30 r_c, q16 f_d) {
  fx::Accumulator<16, 30> acc;
  acc.add(f_b, r_a);
  acc.add(f_d, -r_c);
  return acc.result();
}

Rot3 rot_from_abc(const Vec3& abc) { return rot_from_kuka_abc(abc[0], abc[1], abc[2]); }

}  // namespace

Fault validate(const GravityConfig& cfg) {
  if (cfg.weight_n < q16::zero() || kMaxWeightN < cfg.weight_n) return Fault::InvalidParameter;
  for (q16 c : cfg.cog_mm)
    if (kMaxCogMm < fx::abs(c)) return Fault::InvalidParameter;
  if (!(q16::from_int(-180) < cfg.base_tilt_x_deg) || q16::from_int(180) < cfg.base_tilt_x_deg)
    return Fault::InvalidParameter;
  if (q16::from_int(90) < fx::abs(cfg.base_tilt_y_deg)) return Fault::InvalidParameter;
  return Fault::None;
}

GravityModel prepare(const GravityConfig& cfg) {
  GravityModel m;
  const fx::SinCos phi = fx::sincos_deg(cfg.base_tilt_x_deg);
  const fx::SinCos varphi = fx::sincos_deg(cfg.base_tilt_y_deg);
  // g_B = (-g sin varphi, g sin phi cos varphi, -g cos phi cos varphi): eq. 2's vector.
  m.g_base = {-fx::mul(cfg.weight_n, varphi.sin), fx::mul(fx::mul(cfg.weight_n, phi.sin), varphi.cos),
              -fx::mul(fx::mul(cfg.weight_n, phi.cos), varphi.cos)};
  // mm (Q15.16) -> m (Q1.30): raw * 2^14 / 1000, rounded; |cog| <= 1000 mm is 1 m, inside Q1.30.
  for (std::size_t i = 0; i < 3; ++i)
    m.cog_m[i] = q30::from_raw(sat32(div_round(std::int64_t{cfg.cog_mm[i].raw()} * (std::int64_t{1} << 14), 1000)));
  m.zero = cfg.zero;
  m.sensor_in_flange = rot_from_abc(cfg.sensor_abc_deg);
  m.belt_t = transpose(rot_from_abc(cfg.belt_abc_deg));
  m.g_belt = rot_apply(m.belt_t, m.g_base);
  m.cog_flange_m = rot_apply(m.sensor_in_flange, m.cog_m);
  // G = -[g_T]x R1^T: row i of [g]x is (0, -g2, g1), (g2, 0, -g0), (-g1, g0, 0).
  const Vec3& g = m.g_belt;
  const std::array<Vec3, 3> neg_cross{{{q16::zero(), g[2], -g[1]}, {-g[2], q16::zero(), g[0]}, {g[1], -g[0], q16::zero()}}};
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) {
      fx::Accumulator<16, 30> acc;
      for (std::size_t k = 0; k < 3; ++k) acc.add(neg_cross[i][k], m.belt_t.m[k][j]);
      m.torque_map[i][j] = acc.result();
    }
  return m;
}

Rot3 sensor_rotation(const GravityModel& m, const Pose6& flange_pose) {
  return mul(rot_from_pose(flange_pose), m.sensor_in_flange);
}

Wrench6 gravity_load(const GravityModel& m, const Rot3& sensor_rot) {
  const Vec3 f = rot_apply_transposed(sensor_rot, m.g_base);
  const auto& r = m.cog_m;
  const Vec3 t{cross_term_nm(r[1], f[2], r[2], f[1]), cross_term_nm(r[2], f[0], r[0], f[2]),
               cross_term_nm(r[0], f[1], r[1], f[0])};
  return join(f, t);
}

Wrench6 compensate_sensor(const GravityModel& m, const Wrench6& raw, const Rot3& sensor_rot) {
  const Wrench6 load = gravity_load(m, sensor_rot);
  Wrench6 c;
  for (std::size_t i = 0; i < 6; ++i) c[i] = raw[i] - load[i] - m.zero[i];
  return c;
}

// The header's M S_G form: M applied as R1^T (R(A, B, C) (R_fs v)) to the zero-corrected force and
// torque; the gravity force in T is the constant g_T, its torque G (R(A, B, C) r_F). The rotations
// inline (frames.hpp) with explicit SMULL/SMLAL: ~900 Cortex-M7 instructions per call.
Wrench6 compensate(const GravityModel& m, const Wrench6& raw, const Pose6& flange_pose) {
  const Rot3 k = rot_from_pose(flange_pose);
  const auto to_belt = [&](const Vec3& v) { return rot_apply(m.belt_t, rot_apply(k, rot_apply(m.sensor_in_flange, v))); };
  const Vec3 f = to_belt({raw[0] - m.zero[0], raw[1] - m.zero[1], raw[2] - m.zero[2]});
  const Vec3 t = to_belt({raw[3] - m.zero[3], raw[4] - m.zero[4], raw[5] - m.zero[5]});
  const std::array<q30, 3> r = rot_apply(k, m.cog_flange_m);
  const Vec3 tg = rot_apply(m.torque_map, r);
  const Vec3& g = m.g_belt;
  return Wrench6{{f[0] - g[0], f[1] - g[1], f[2] - g[2], t[0] - tg[0], t[1] - tg[1], t[2] - tg[2]}};
}

}  // namespace bf::sensing
