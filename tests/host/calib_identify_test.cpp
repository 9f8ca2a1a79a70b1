// Identification of the 12 gravity parameters from simulated static poses with known truth.
// Noise: force sigma 0.1 N per axis, torque sigma 0.00345 N*m per axis (0.1 N * 10/290 m, the
// Mini45 SI-290-10 torque/force range ratio). Seeded, deterministic.
#include "host-tools/lib/calib/identify.hpp"
#include "host-tools/lib/calib/simulate.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <CppUTest/TestHarness.h>

using namespace bf::calib;

namespace {

struct Errors {
  double weight_pct, cog_mm, f0_n, m0_nm, tilt_deg;
};

Errors errors(const GravityParams& got, const GravityParams& truth) {
  return {std::fabs(got.weight_n - truth.weight_n) / truth.weight_n * 100.0, (got.cog_mm - truth.cog_mm).cwiseAbs().maxCoeff(),
          (got.f0 - truth.f0).cwiseAbs().maxCoeff(), (got.m0 - truth.m0).cwiseAbs().maxCoeff(),
          std::fmax(std::fabs(got.tilt_x_deg - truth.tilt_x_deg), std::fabs(got.tilt_y_deg - truth.tilt_y_deg))};
}

void check_within_spec(const Errors& e) {
  CHECK(e.weight_pct <= 0.5);
  CHECK(e.cog_mm <= 1.0);
  CHECK(e.f0_n <= 0.1);
  CHECK(e.m0_nm <= 0.005);
  CHECK(e.tilt_deg <= 0.2);
}

std::string message_of(const std::vector<Sample>& s) {
  try {
    identify(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_GROUP(CalibIdentify){};

TEST(CalibIdentify, NoiseFreeRecoversEveryParameterExactly) {
  GravityParams truth = demo_params();
  truth.sensor_abc_deg = {30, 0, 0};
  SimOptions o;
  o.noise_n = 0;
  o.noise_nm = 0;
  IdentifyOptions io;
  io.sensor_abc_deg = truth.sensor_abc_deg;
  const Identification id = identify(simulate_samples(truth, o), io);
  const Errors e = errors(id.params, truth);
  CHECK(e.weight_pct < 1e-9 && e.cog_mm < 1e-9 && e.f0_n < 1e-9 && e.m0_nm < 1e-9 && e.tilt_deg < 1e-9);
  CHECK(id.force_norm.max_abs < 1e-9);
  CHECK(id.well_conditioned);
}

TEST(CalibIdentify, TwentyNoisyPosesMeetTheAccuracySpec) {
  const GravityParams truth = demo_params();
  SimOptions o;  // 20 poses, 0.1 N, matched torque noise, seed 1
  const Identification id = identify(simulate_samples(truth, o));
  check_within_spec(errors(id.params, truth));
  // The residual after compensation is the sensor noise: per-axis variance near 0.1^2.
  for (int k = 0; k < 3; ++k) CHECK(id.residual[static_cast<std::size_t>(k)].variance < 0.03);
  // The joint fit's f0 makes the sensor-frame force residuals sum to zero; the belt-frame ones
  // (rotated per pose) nearly (the linear fit's are exactly zero: CalibJointFit.LinearOptionIsThePlainFit).
  for (int k = 0; k < 3; ++k) CHECK(std::fabs(id.residual[static_cast<std::size_t>(k)].mean) < 1e-6);
  CHECK(std::fabs(id.belt_normal.mean) < 0.02);
  CHECK(id.loo_done);
  CHECK(id.loo_belt_normal.variance > id.belt_normal.variance);  // unseen poses are predicted less well
  CHECK(id.loo_belt_normal.variance < 0.05);
  CHECK(id.cond_force < 3 && id.cond_torque < 3);
}

TEST(CalibIdentify, SpecHoldsOnEveryOneOfAHundredSeeds) {
  const GravityParams truth = demo_params();
  IdentifyOptions io;
  io.leave_one_out = false;
  io.suggest_poses = 0;
  for (std::uint64_t seed = 1; seed <= 100; ++seed) {
    SimOptions o;
    o.seed = seed;
    check_within_spec(errors(identify(simulate_samples(truth, o), io).params, truth));
  }
}

TEST(CalibIdentify, CeilingMountedRobotAndTurnedSensor) {
  GravityParams truth = demo_params();
  truth.tilt_x_deg = 179.2;
  truth.tilt_y_deg = 2.0;
  truth.sensor_abc_deg = {-90, 0, 180};
  SimOptions o;
  o.seed = 5;
  IdentifyOptions io;
  io.sensor_abc_deg = truth.sensor_abc_deg;
  check_within_spec(errors(identify(simulate_samples(truth, o), io).params, truth));
}

TEST(CalibIdentify, NarrowPoseSetIsFlaggedWithAdvice) {
  SimOptions o;
  o.a_range_deg = o.b_range_deg = o.c_range_deg = 8;
  const Identification id = identify(simulate_samples(demo_params(), o));
  CHECK_FALSE(id.well_conditioned);
  CHECK(id.cond_force > 8);
  CHECK(!id.advice.empty());
  CHECK(contains(id.advice[0], "gravity stayed within"));
  // With A = B = C = 0 +- 8 deg gravity stays near sensor -z: that is the axis named.
  CHECK(std::fabs(id.weak_axis.z()) > 0.95);
}

TEST(CalibIdentify, PlanarPoseSetNamesThePlaneNormal) {
  SimOptions o;
  o.a_range_deg = 0;
  o.b_range_deg = 8;
  o.c_range_deg = 180;  // rotations mostly about flange x: gravity circles in the sensor y-z plane
  const Identification id = identify(simulate_samples(demo_params(), o));
  CHECK_FALSE(id.well_conditioned);
  CHECK(contains(id.advice[0], "plane normal to sensor axis"));
  CHECK(std::fabs(id.weak_axis.x()) > 0.95);
}

TEST(CalibIdentify, RefusesTooFewPoses) {
  SimOptions o;
  o.poses = 5;
  const std::string m = message_of(simulate_samples(demo_params(), o));
  CHECK(contains(m, "too few poses: 5 given, at least 6"));
}

TEST(CalibIdentify, RefusesPosesThatAreAllAlike) {
  SimOptions o;
  o.a_range_deg = o.b_range_deg = o.c_range_deg = 2;
  CHECK(contains(message_of(simulate_samples(demo_params(), o)), "poses are alike"));
}

TEST(CalibIdentify, RefusesRotationsAboutGravityOnly) {
  SimOptions o;
  o.b_range_deg = o.c_range_deg = 0;  // only A turns: about the (nearly) vertical base z
  const std::string m = message_of(simulate_samples(demo_params(), o));
  CHECK(contains(m, "degenerate pose set"));
  CHECK(contains(m, "(0.00, 0.00, 1.00)"));
}

TEST(CalibIdentify, RefusesNonFiniteValuesNamingTheLine) {
  std::vector<Sample> s = simulate_samples(demo_params(), SimOptions{});
  s[3].wrench[4] = NAN;
  s[3].line = 17;
  CHECK(contains(message_of(s), "line 17: value is not a finite number"));
  s[3].line = 0;
  CHECK(contains(message_of(s), "sample 4: value is not a finite number"));
}

TEST(CalibIdentify, StatsAreUnbiased) {
  const Stats s = stats_of({1.0, 2.0, 3.0, 6.0});
  DOUBLES_EQUAL(3.0, s.mean, 1e-12);
  DOUBLES_EQUAL(14.0 / 3.0, s.variance, 1e-12);
  DOUBLES_EQUAL(6.0, s.max_abs, 1e-12);
}

TEST(CalibIdentify, LiveCollectorAveragesStillPosesOnly) {
  StaticPoseCollector::Options o;
  o.window = 50;
  StaticPoseCollector c(o);
  const GravityParams truth = demo_params();
  auto hold = [&](const Eigen::Vector3d& abc, int readings, double wobble) {
    int made = 0;
    for (int i = 0; i < readings; ++i) {
      Vector6d w = predict_raw(truth, abc);
      w[0] += (i % 2 ? wobble : -wobble);
      made += c.feed(abc, w) ? 1 : 0;
    }
    return made;
  };
  CHECK_EQUAL(1, hold({0, 30, 0}, 60, 0.05));
  CHECK_EQUAL(0, hold({0, 31, 0}, 60, 0.05));   // only 1 deg away: not a new pose
  CHECK_EQUAL(0, hold({0, 60, 0}, 60, 2.0));    // wrench scatter too large (vibration, contact)
  CHECK_EQUAL(1, hold({90, 60, 45}, 100, 0.0)); // two windows at one pose: one sample
  CHECK_EQUAL(2u, c.samples().size());
  // The stored wrench is the window's mean (the wobble averages out over the even window).
  DOUBLES_EQUAL(predict_raw(truth, {0, 30, 0})[0], c.samples()[0].wrench[0], 1e-12);
}
