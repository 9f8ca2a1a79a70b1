#include "firmware/sensing/gravity_compensation.hpp"

#include <cmath>
#include <cstdint>

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::sensing;
using namespace bf::fx::literals;

namespace {

// 5 kg tool, CoG 10 mm off the sensor axis and 100 mm out along it.
GravityConfig tool() {
  GravityConfig c;
  c.weight_n = 50_q16;
  c.cog_mm = {10_q16, 0_q16, 100_q16};
  return c;
}

Pose6 pose(double a, double b, double c) {
  Pose6 p;
  p.a = q16::from_double(a);
  p.b = q16::from_double(b);
  p.c = q16::from_double(c);
  return p;
}

void check_wrench(const double (&expect)[6], const Wrench6& w, double tol) {
  for (std::size_t i = 0; i < 6; ++i) DOUBLES_EQUAL(expect[i], w[i].to_double(), tol);
}

}  // namespace

TEST_GROUP(GravityCompensation){};

TEST(GravityCompensation, FlangeDownFloorRobotLoadIsWeightAlongMinusZ) {
  const GravityModel m = prepare(tool());
  // r x f = (10, 0, 100) x (0, 0, -50) = (0, 500, 0) N*mm = (0, 0.5, 0) N*m.
  const double expect[6] = {0, 0, -50, 0, 0.5, 0};
  check_wrench(expect, gravity_load(m, sensor_rotation(m, pose(0, 0, 0))), 2e-5);
}

TEST(GravityCompensation, RotatingAboutFlangeXTurnsGravityIntoSensorY) {
  const GravityModel m = prepare(tool());
  // C = 90: R^T (0, 0, -g) = (0, -g, 0); r x f = (10, 0, 100) x (0, -50, 0) = (5000, 0, -500) N*mm.
  const double expect[6] = {0, -50, 0, 5.0, 0, -0.5};
  check_wrench(expect, gravity_load(m, sensor_rotation(m, pose(0, 0, 90))), 2e-5);
}

TEST(GravityCompensation, CeilingMountedBaseFlipsGravity) {
  GravityConfig c = tool();
  c.base_tilt_x_deg = 180_q16;
  const GravityModel m = prepare(c);
  const double expect[6] = {0, 0, 50, 0, -0.5, 0};
  check_wrench(expect, gravity_load(m, sensor_rotation(m, pose(0, 0, 0))), 2e-5);
}

TEST(GravityCompensation, BaseTiltVectorIsEquationTwo) {
  GravityConfig c = tool();
  c.base_tilt_x_deg = q16::from_double(3.5);
  c.base_tilt_y_deg = q16::from_double(-2.25);
  const GravityModel m = prepare(c);
  const double phi = 3.5 * 3.14159265358979323846 / 180, varphi = -2.25 * 3.14159265358979323846 / 180;
  DOUBLES_EQUAL(-50 * std::sin(varphi), m.g_base[0].to_double(), 2e-5);
  DOUBLES_EQUAL(50 * std::sin(phi) * std::cos(varphi), m.g_base[1].to_double(), 2e-5);
  DOUBLES_EQUAL(-50 * std::cos(phi) * std::cos(varphi), m.g_base[2].to_double(), 2e-5);
}

TEST(GravityCompensation, RemovesLoadAndZeroDriftLeavingContact) {
  GravityConfig c = tool();
  c.zero = Wrench6{{1.5_q16, -0.75_q16, 3_q16, 0.02_q16, -0.01_q16, 0.005_q16}};
  const GravityModel m = prepare(c);
  const Pose6 p = pose(0, 0, 90);
  // Raw = S_G + zero + contact (contact: 12 N along sensor z, 0.3 N*m about sensor x).
  const Wrench6 load = gravity_load(m, sensor_rotation(m, p));
  const Wrench6 contact{{0_q16, 0_q16, 12_q16, 0.3_q16, 0_q16, 0_q16}};
  Wrench6 raw;
  for (std::size_t i = 0; i < 6; ++i) raw[i] = load[i] + c.zero[i] + contact[i];
  const double in_sensor[6] = {0, 0, 12, 0.3, 0, 0};
  check_wrench(in_sensor, compensate_sensor(m, raw, sensor_rotation(m, p)), 1e-4);
  // Belt frame = base frame (R1 = I): sensor z is base -y when C = 90.
  const double in_belt[6] = {0, -12, 0, 0.3, 0, 0};
  check_wrench(in_belt, compensate(m, raw, p), 1e-4);
}

TEST(GravityCompensation, BeltFrameRotatesTheResult) {
  GravityConfig c = tool();
  c.belt_abc_deg = {0_q16, 0_q16, 180_q16};  // belt normal (T z) along base -z
  const Pose6 p = pose(0, 0, 0);
  const GravityModel m = prepare(c);
  const Wrench6 load = gravity_load(m, sensor_rotation(m, p));
  Wrench6 raw = load;
  raw[2] = raw[2] + 20_q16;  // contact pushes the tool up along sensor (= base) z
  const double expect[6] = {0, 0, -20, 0, 0, 0};
  check_wrench(expect, compensate(c, raw, p), 1e-4);
}

TEST(GravityCompensation, SensorInFlangeRotationIsApplied) {
  GravityConfig c = tool();
  c.sensor_abc_deg = {90_q16, 0_q16, 0_q16};  // sensor turned 90 deg about the flange z axis
  const GravityModel m = prepare(c);
  // Pose C = 90 puts gravity along flange -y, which is sensor +x... R_fs^T (0,-50,0) = (-50, 0, 0).
  const Wrench6 load = gravity_load(m, sensor_rotation(m, pose(0, 0, 90)));
  DOUBLES_EQUAL(-50.0, load[0].to_double(), 2e-5);
  DOUBLES_EQUAL(0.0, load[1].to_double(), 2e-5);
  DOUBLES_EQUAL(0.0, load[2].to_double(), 2e-5);
}

TEST(GravityCompensation, ValidateRejectsOutOfRangeParameters) {
  CHECK(validate(tool()) == Fault::None);
  GravityConfig c = tool();
  c.weight_n = -1_q16;
  CHECK(validate(c) == Fault::InvalidParameter);
  c = tool();
  c.weight_n = 1001_q16;
  CHECK(validate(c) == Fault::InvalidParameter);
  c = tool();
  c.cog_mm[1] = -1000.5_q16;
  CHECK(validate(c) == Fault::InvalidParameter);
  c = tool();
  c.base_tilt_y_deg = 90.5_q16;
  CHECK(validate(c) == Fault::InvalidParameter);
  c = tool();
  c.base_tilt_x_deg = -180_q16;  // the half-open range: 180 is the ceiling mount, -180 the same
  CHECK(validate(c) == Fault::InvalidParameter);
  c.base_tilt_x_deg = 180_q16;
  CHECK(validate(c) == Fault::None);
  c.weight_n = kMaxWeightN;
  c.cog_mm = {kMaxCogMm, -kMaxCogMm, kMaxCogMm};
  CHECK(validate(c) == Fault::None);
}

TEST(GravityCompensation, ExtremeParametersAndInputsSaturateNotWrap) {
  GravityConfig c;
  c.weight_n = kMaxWeightN;
  c.cog_mm = {kMaxCogMm, kMaxCogMm, kMaxCogMm};
  const GravityModel m = prepare(c);
  const Pose6 p = pose(0, 45, 45);
  const Wrench6 load = gravity_load(m, sensor_rotation(m, p));
  // Worst torque: |r x f| <= |r| |f| = 1732 mm * 1000 N / 1000 = 1732 N*m, well inside Q15.16.
  for (std::size_t i = 3; i < 6; ++i) CHECK(std::fabs(load[i].to_double()) <= 1733.0);
  Wrench6 raw;
  for (std::size_t i = 0; i < 6; ++i) raw[i] = (i % 2 == 0) ? q16::max() : q16::min();
  const Wrench6 s = compensate_sensor(m, raw, sensor_rotation(m, p));
  for (std::size_t i = 0; i < 6; ++i) {
    // Each component either saturated at the raw's own sign or moved toward zero: never flipped sign.
    if (i % 2 == 0) CHECK(s[i].raw() > 0);
    else CHECK(s[i].raw() < 0);
  }
}

// compensate() (the header's M S_G form, constants derived in prepare()) against eq. 3 applied to
// eq. 1 literally (compensate_sensor in the sensor frame, then R1^T R_s built as a matrix): the
// same quantity with other roundings, so within a few Q15.16 LSB on random tools, mounts, poses
// and wrenches (measured max 2 LSB).
TEST(GravityCompensation, PerCycleFormEqualsTheLiteralForm) {
  std::uint32_t s = 2024;
  const auto u = [&s](double lo, double hi) {
    s = s * 1664525u + 1013904223u;
    return lo + (hi - lo) * static_cast<double>(s >> 8) / 16777216.0;
  };
  std::int32_t worst = 0;
  for (int tool = 0; tool < 40; ++tool) {
    GravityConfig c;
    c.weight_n = q16::from_double(u(5, 200));
    for (auto& v : c.cog_mm) v = q16::from_double(u(-150, 150));
    for (std::size_t i = 0; i < 6; ++i) c.zero[i] = q16::from_double(i < 3 ? u(-5, 5) : u(-0.3, 0.3));
    c.base_tilt_x_deg = q16::from_double(tool % 2 == 0 ? u(-5, 5) : 180 - u(0, 5));
    c.base_tilt_y_deg = q16::from_double(u(-5, 5));
    c.sensor_abc_deg = {q16::from_double(u(-180, 180)), q16::from_double(u(-10, 10)), q16::from_double(u(-10, 10))};
    c.belt_abc_deg = {q16::from_double(u(-180, 180)), q16::from_double(u(-89, 89)), q16::from_double(u(-180, 180))};
    const GravityModel m = prepare(c);
    for (int k = 0; k < 50; ++k) {
      const Pose6 p = pose(u(-180, 180), u(-89, 89), u(-180, 180));
      Wrench6 raw;
      for (std::size_t i = 0; i < 6; ++i) raw[i] = q16::from_double(i < 3 ? u(-250, 250) : u(-10, 10));
      const Rot3 rs = sensor_rotation(m, p);
      const Wrench6 sc = compensate_sensor(m, raw, rs);
      const Rot3 to_belt = mul(m.belt_t, rs);
      const Vec3 f = rot_apply(to_belt, Vec3{sc[0], sc[1], sc[2]}), t = rot_apply(to_belt, Vec3{sc[3], sc[4], sc[5]});
      const Wrench6 literal{{f[0], f[1], f[2], t[0], t[1], t[2]}};
      const Wrench6 fast = compensate(m, raw, p);
      for (std::size_t i = 0; i < 6; ++i) {
        const std::int32_t d = fast[i].raw() - literal[i].raw();
        worst = d > worst ? d : (-d > worst ? -d : worst);
      }
    }
  }
  CHECK_TEXT(worst <= 4, StringFromFormat("max |fast - literal| = %d LSB", static_cast<int>(worst)).asCharString());
}
