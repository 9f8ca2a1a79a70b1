#include "firmware/sensing/gravity_compensation.hpp"

#include <cmath>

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
