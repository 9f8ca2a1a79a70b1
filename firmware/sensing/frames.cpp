#include "firmware/sensing/frames.hpp"

#include "firmware/fixed/trig.hpp"

namespace bf::sensing {
namespace {

using fx::Accumulator;

constexpr q30 neg(q30 v) { return -v; }

// Products of sines and cosines (|x| <= 1 exactly: sincos_deg clamps) need no saturation: a
// product is at most 1, and each a*b + c*d below is an entry of a rotation matrix, |entry| <= 1
// plus a few LSB of rounding: inside Q1.30's [-2, 2). Same rounding as q30's operator* and
// fx::Accumulator (the bench checksum and the golden vectors are unchanged).
constexpr q30 unit_mul(q30 a, q30 b) {
  return q30::from_raw(static_cast<std::int32_t>(fx::detail::shr_round(fx::detail::mul64(a.raw(), b.raw()), 30)));
}
// a*b + c*d in Q1.30 with one rounding.
constexpr q30 dot2(q30 a, q30 b, q30 c, q30 d) {
  return q30::from_raw(static_cast<std::int32_t>(
      fx::detail::shr_round(fx::detail::mac64(fx::detail::mul64(a.raw(), b.raw()), c.raw(), d.raw()), 30)));
}

}  // namespace

Rot3 rot_identity() {
  Rot3 r;
  for (std::size_t i = 0; i < 3; ++i) r.m[i][i] = q30::one();
  return r;
}

Rot3 rot_x(q16 deg) {
  const fx::SinCos t = fx::sincos_deg(deg);
  Rot3 r;
  r.m[0] = {q30::one(), q30::zero(), q30::zero()};
  r.m[1] = {q30::zero(), t.cos, neg(t.sin)};
  r.m[2] = {q30::zero(), t.sin, t.cos};
  return r;
}

Rot3 rot_y(q16 deg) {
  const fx::SinCos t = fx::sincos_deg(deg);
  Rot3 r;
  r.m[0] = {t.cos, q30::zero(), t.sin};
  r.m[1] = {q30::zero(), q30::one(), q30::zero()};
  r.m[2] = {neg(t.sin), q30::zero(), t.cos};
  return r;
}

Rot3 rot_z(q16 deg) {
  const fx::SinCos t = fx::sincos_deg(deg);
  Rot3 r;
  r.m[0] = {t.cos, neg(t.sin), q30::zero()};
  r.m[1] = {t.sin, t.cos, q30::zero()};
  r.m[2] = {q30::zero(), q30::zero(), q30::one()};
  return r;
}

Rot3 rot_from_kuka_abc(q16 a_deg, q16 b_deg, q16 c_deg) {
  const fx::SinCos a = fx::sincos_deg(a_deg), b = fx::sincos_deg(b_deg), c = fx::sincos_deg(c_deg);
  // The two triple products share cos(A) sin(B) and sin(A) sin(B): round those once.
  const q30 ca_sb = unit_mul(a.cos, b.sin);
  const q30 sa_sb = unit_mul(a.sin, b.sin);
  Rot3 r;
  r.m[0] = {unit_mul(a.cos, b.cos), dot2(ca_sb, c.sin, neg(a.sin), c.cos), dot2(ca_sb, c.cos, a.sin, c.sin)};
  r.m[1] = {unit_mul(a.sin, b.cos), dot2(sa_sb, c.sin, a.cos, c.cos), dot2(sa_sb, c.cos, neg(a.cos), c.sin)};
  r.m[2] = {neg(b.sin), unit_mul(b.cos, c.sin), unit_mul(b.cos, c.cos)};
  return r;
}

Rot3 mul(const Rot3& l, const Rot3& r) {
  Rot3 out;
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) {
      Accumulator<30, 30> acc;
      for (std::size_t k = 0; k < 3; ++k) acc.add(l.m[i][k], r.m[k][j]);
      out.m[i][j] = acc.result();
    }
  return out;
}

Rot3 transpose(const Rot3& r) {
  Rot3 t;
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) t.m[i][j] = r.m[j][i];
  return t;
}

}  // namespace bf::sensing
