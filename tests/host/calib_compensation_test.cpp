// Goal test of the fixed-point contact-force perception (firmware/sensing/gravity_compensation):
// a noise-free sensor simulated by the double model, 50 random poses and tools, error <= 0.05 N.
#include "host-tools/lib/calib/fixed_check.hpp"
#include "host-tools/lib/calib/gravity_model.hpp"

#include <cmath>

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::calib;

TEST_GROUP(CalibCompensation){};

TEST(CalibCompensation, FiftyRandomPosesWithinFiveHundredthsOfANewton) {
  const FixedCheck c = check_fixed_against_double(50, 1);
  CHECK_EQUAL(50, c.poses);
  CHECK(c.max_contact_err_n <= 0.05);  // the requirement
  // What the arithmetic actually achieves (measured 2.2e-5 N): a few Q15.16 LSB. A regression in
  // the trig, the rotations or the torque scaling shows up here long before 0.05 N.
  CHECK(c.max_contact_err_n < 2e-4);
  CHECK(c.max_force_err_n < 2e-4);
  CHECK(c.max_torque_err_nm < 2e-4);
}

TEST(CalibCompensation, ManyToolsAndPosesStayWithinAFewLsb) {
  const FixedCheck c = check_fixed_against_double(2000, 77);
  CHECK(c.max_contact_err_n < 2e-4);
  CHECK(c.max_torque_err_nm < 2e-4);
}

TEST(CalibCompensation, DoubleModelRotationIsKukaZyx) {
  // A = 30, B = 20, C = 10 against the elementary product written out.
  const double d = M_PI / 180;
  Eigen::Matrix3d rz, ry, rx;
  rz << std::cos(30 * d), -std::sin(30 * d), 0, std::sin(30 * d), std::cos(30 * d), 0, 0, 0, 1;
  ry << std::cos(20 * d), 0, std::sin(20 * d), 0, 1, 0, -std::sin(20 * d), 0, std::cos(20 * d);
  rx << 1, 0, 0, 0, std::cos(10 * d), -std::sin(10 * d), 0, std::sin(10 * d), std::cos(10 * d);
  CHECK((rot_kuka(30, 20, 10) - rz * ry * rx).norm() < 1e-12);
}

TEST(CalibCompensation, TiltAnglesRoundTripIncludingCeilingMount) {
  const double cases[][2] = {{0, 0}, {1.5, -0.8}, {-30, 45}, {180, 0}, {179, -3}, {-179, 10}, {90, 0}, {0, -89}};
  for (const auto& c : cases) {
    double w = 0, x = 0, y = 0;
    tilt_from_gravity(gravity_in_base(45.0, c[0], c[1]), w, x, y);
    DOUBLES_EQUAL(45.0, w, 1e-9);
    DOUBLES_EQUAL(c[0], x, 1e-9);
    DOUBLES_EQUAL(c[1], y, 1e-9);
  }
}

TEST(CalibCompensation, FirmwareAndModelAgreeOnTheParameterRanges) {
  GravityParams p;
  p.weight_n = 45;
  CHECK(sensing::validate(to_config(p)) == Fault::None);
  p.tilt_y_deg = 91;
  CHECK(sensing::validate(to_config(p)) == Fault::InvalidParameter);
}
