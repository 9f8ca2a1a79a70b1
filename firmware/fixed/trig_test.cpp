#include "firmware/fixed/trig.hpp"

#include <cmath>
#include <cstdint>

#include <CppUTest/TestHarness.h>

using namespace bf::fx;
using namespace bf::fx::literals;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Exact reference: the q16 input's exact value, wrapped in double (fmod is exact), then std::sin.
double ref_sin(q16 deg) { return std::sin(std::fmod(deg.to_double(), 360.0) * kPi / 180.0); }
double ref_cos(q16 deg) { return std::cos(std::fmod(deg.to_double(), 360.0) * kPi / 180.0); }

struct ErrorStats {
  double max_sin = 0, max_cos = 0, max_pyth = 0;
  long n = 0;
  void add(q16 a) {
    const SinCos sc = sincos_deg(a);
    max_sin = std::fmax(max_sin, std::fabs(sc.sin.to_double() - ref_sin(a)));
    max_cos = std::fmax(max_cos, std::fabs(sc.cos.to_double() - ref_cos(a)));
    const double p = sc.sin.to_double() * sc.sin.to_double() + sc.cos.to_double() * sc.cos.to_double();
    max_pyth = std::fmax(max_pyth, std::fabs(p - 1.0));
    ++n;
  }
};

}  // namespace

TEST_GROUP(Trig){};

TEST(Trig, ExactAtQuadrantPoints) {
  const q16 angles[] = {0_q16, 90_q16, 180_q16, 270_q16, 360_q16, -90_q16, -180_q16, -270_q16, -360_q16, 720_q16};
  const int sin_expect[] = {0, 1, 0, -1, 0, -1, 0, 1, 0, 0};
  const int cos_expect[] = {1, 0, -1, 0, 1, 0, -1, 0, 1, 1};
  for (int i = 0; i < 10; ++i) {
    const SinCos sc = sincos_deg(angles[i]);
    CHECK_EQUAL(sin_expect[i] * (1 << 30), sc.sin.raw());
    CHECK_EQUAL(cos_expect[i] * (1 << 30), sc.cos.raw());
  }
}

TEST(Trig, KnownValues) {
  DOUBLES_EQUAL(0.5, sin_deg(30_q16).to_double(), kTrigMaxError);
  DOUBLES_EQUAL(0.5, cos_deg(60_q16).to_double(), kTrigMaxError);
  DOUBLES_EQUAL(-0.5, sin_deg(-30_q16).to_double(), kTrigMaxError);
  DOUBLES_EQUAL(std::sqrt(0.5), sin_deg(45_q16).to_double(), kTrigMaxError);
  DOUBLES_EQUAL(std::sqrt(0.5), cos_deg(-45_q16).to_double(), kTrigMaxError);
  DOUBLES_EQUAL(ref_sin(q16::ratio(1, 10)), sin_deg(q16::ratio(1, 10)).to_double(), kTrigMaxError);
}

TEST(Trig, SymmetryOddAndEven) {
  // int64 counter: an int32 one overflows on its last step (UB; at -O2 on the target an endless loop).
  for (std::int64_t raw = 1; raw < (std::int64_t{32767} << 16); raw += 99991) {
    const q16 a = q16::from_raw(static_cast<std::int32_t>(raw));
    const SinCos p = sincos_deg(a), m = sincos_deg(-a);
    LONGS_EQUAL(p.sin.raw(), -m.sin.raw());  // bit-exact: the fold makes -a take a's path
    LONGS_EQUAL(p.cos.raw(), m.cos.raw());
  }
}

// Dense grid over two full turns (every 61st representable angle: 773k points), both signs.
TEST(Trig, MaxErrorOnDenseGridBelowStatedBound) {
  ErrorStats e;
  for (std::int64_t raw = -(std::int64_t{360} << 16); raw <= (std::int64_t{360} << 16); raw += 61)
    e.add(q16::from_raw(static_cast<std::int32_t>(raw)));
  // Every fractional step just after and before each integer degree (the table seams).
  for (std::int32_t k = -360; k <= 360; ++k)
    for (std::int32_t f : {1, 2, 65535, 65534, 32768}) e.add(q16::from_raw(k * 65536 + f));
  CHECK(e.max_sin < kTrigMaxError);
  CHECK(e.max_cos < kTrigMaxError);
  CHECK(e.max_pyth < 3 * kTrigMaxError);
}

// Huge angles wrap exactly: the full Q15.16 range, including its two ends.
TEST(Trig, HugeAnglesWrap) {
  ErrorStats e;
  e.add(q16::max());
  e.add(q16::min());
  e.add(q16::from_int(32760));  // 32760 = 91 * 360: exactly 0
  CHECK_EQUAL(0, sin_deg(q16::from_int(32760)).raw());
  CHECK_EQUAL(1 << 30, cos_deg(q16::from_int(-32760)).raw());
  std::uint32_t x = 12345u;  // deterministic LCG over the whole raw range
  for (int i = 0; i < 200000; ++i) {
    x = x * 1664525u + 1013904223u;
    e.add(q16::from_raw(static_cast<std::int32_t>(x)));
  }
  CHECK(e.max_sin < kTrigMaxError);
  CHECK(e.max_cos < kTrigMaxError);
}

TEST(Trig, OutputNeverLeavesUnitRange) {
  for (std::int32_t raw = (89 << 16); raw < (91 << 16); ++raw) {
    const SinCos sc = sincos_deg(q16::from_raw(raw));
    CHECK(sc.sin.raw() <= (1 << 30) && sc.sin.raw() >= -(1 << 30));
    CHECK(sc.cos.raw() <= (1 << 30) && sc.cos.raw() >= -(1 << 30));
  }
}
