#include "firmware/sensing/frames.hpp"

#include <cmath>
#include <cstdint>

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::sensing;
using namespace bf::fx::literals;

namespace {

constexpr double kPi = 3.14159265358979323846;
using M3 = double[3][3];

// Double-precision reference of Rz(a) Ry(b) Rx(c), written out by hand.
void ref_kuka(double a, double b, double c, M3 r) {
  a *= kPi / 180; b *= kPi / 180; c *= kPi / 180;
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b), cc = std::cos(c), sc = std::sin(c);
  const double m[3][3] = {{ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc},
                          {sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc},
                          {-sb, cb * sc, cb * cc}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = m[i][j];
}

double max_entry_error(const Rot3& r, const M3 ref) {
  double e = 0;
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) e = std::fmax(e, std::fabs(r.m[i][j].to_double() - ref[i][j]));
  return e;
}

std::uint32_t lcg(std::uint32_t& s) { return s = s * 1664525u + 1013904223u; }
double uniform(std::uint32_t& s, double lo, double hi) { return lo + (hi - lo) * (lcg(s) >> 8) / 16777216.0; }

}  // namespace

TEST_GROUP(Frames){};

TEST(Frames, KukaAbcMatchesDoubleReference) {
  std::uint32_t seed = 7;
  double worst = 0;
  for (int n = 0; n < 2000; ++n) {
    const q16 a = q16::from_double(uniform(seed, -180, 180)), b = q16::from_double(uniform(seed, -90, 90)),
              c = q16::from_double(uniform(seed, -180, 180));
    M3 ref;
    ref_kuka(a.to_double(), b.to_double(), c.to_double(), ref);
    worst = std::fmax(worst, max_entry_error(rot_from_kuka_abc(a, b, c), ref));
  }
  CHECK(worst < 1e-8);  // trig 3e-9 per factor, one rounding per product
}

TEST(Frames, KukaAbcEqualsProductOfElementaryRotations) {
  const q16 a = q16::ratio(3712, 100), b = q16::ratio(-6345, 100), c = q16::ratio(17081, 100);
  const Rot3 direct = rot_from_kuka_abc(a, b, c);
  const Rot3 composed = mul(mul(rot_z(a), rot_y(b)), rot_x(c));
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) CHECK(std::abs(direct.m[i][j].raw() - composed.m[i][j].raw()) <= 8);
}

TEST(Frames, AxisConventions) {
  // A = 90: the flange x axis points along base y.
  const Vec3 x{1_q16, 0_q16, 0_q16};
  const Vec3 y = rot_apply(rot_from_kuka_abc(90_q16, 0_q16, 0_q16), x);
  CHECK(y[0] == 0_q16 && y[1] == 1_q16 && y[2] == 0_q16);
  // B = 90: flange x points along base -z.
  const Vec3 z = rot_apply(rot_from_kuka_abc(0_q16, 90_q16, 0_q16), x);
  CHECK(z[0] == 0_q16 && z[1] == 0_q16 && z[2] == -1_q16);
  // C = 90: flange y points along base z.
  const Vec3 yz = rot_apply(rot_from_kuka_abc(0_q16, 0_q16, 90_q16), Vec3{0_q16, 1_q16, 0_q16});
  CHECK(yz[0] == 0_q16 && yz[1] == 0_q16 && yz[2] == 1_q16);
}

TEST(Frames, OrthonormalAndTransposeInverts) {
  const Rot3 r = rot_from_kuka_abc(q16::ratio(-12345, 100), q16::ratio(4321, 100), q16::ratio(9999, 100));
  const Rot3 i = mul(r, transpose(r));
  for (std::size_t a = 0; a < 3; ++a)
    for (std::size_t b = 0; b < 3; ++b) DOUBLES_EQUAL(a == b ? 1.0 : 0.0, i.m[a][b].to_double(), 1e-8);
  const Vec3 v{q16::ratio(12345, 100), q16::ratio(-6789, 10), q16::ratio(42, 1)};
  const Vec3 back = rot_apply_transposed(r, rot_apply(r, v));
  for (std::size_t k = 0; k < 3; ++k) DOUBLES_EQUAL(v[k].to_double(), back[k].to_double(), 3e-5);  // 2 q16 LSB
}

TEST(Frames, RotatedVectorMatchesDouble) {
  std::uint32_t seed = 99;
  double worst = 0;
  for (int n = 0; n < 500; ++n) {
    const double a = uniform(seed, -180, 180), b = uniform(seed, -90, 90), c = uniform(seed, -180, 180);
    const Rot3 r = rot_from_kuka_abc(q16::from_double(a), q16::from_double(b), q16::from_double(c));
    M3 ref;
    ref_kuka(q16::from_double(a).to_double(), q16::from_double(b).to_double(), q16::from_double(c).to_double(), ref);
    const Vec3 v{q16::from_double(uniform(seed, -300, 300)), q16::from_double(uniform(seed, -300, 300)),
                 q16::from_double(uniform(seed, -300, 300))};
    const Vec3 w = rot_apply(r, v), wt = rot_apply_transposed(r, v);
    for (int i = 0; i < 3; ++i) {
      double e = 0, et = 0;
      for (int k = 0; k < 3; ++k) {
        e += ref[i][k] * v[static_cast<std::size_t>(k)].to_double();
        et += ref[k][i] * v[static_cast<std::size_t>(k)].to_double();
      }
      worst = std::fmax(worst, std::fabs(e - w[static_cast<std::size_t>(i)].to_double()));
      worst = std::fmax(worst, std::fabs(et - wt[static_cast<std::size_t>(i)].to_double()));
    }
  }
  CHECK(worst < 2e-5);  // half a q16 LSB (7.6e-6) + |v| (520 N max) * 1e-8
}

TEST(Frames, SaturatesInsteadOfWrapping) {
  // A 45 deg turn of (max, max, 0) has x = 0 and y = sqrt(2) * 32768: beyond Q15.16, so y saturates.
  const Vec3 big{q16::max(), q16::max(), 0_q16};
  const Vec3 w = rot_apply(rot_z(45_q16), big);
  CHECK(w[1] == q16::max());
  CHECK(std::abs(w[0].raw()) < 64);
  const Vec3 neg_big{q16::min(), q16::min(), 0_q16};
  CHECK(rot_apply(rot_z(45_q16), neg_big)[1] == q16::min());
}
