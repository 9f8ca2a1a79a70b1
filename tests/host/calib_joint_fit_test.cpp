// The joint weighted non-linear fit of the 12 gravity parameters (host-tools/lib/calib/joint_fit.*):
// its Jacobian, its accuracy against the plain two-stage linear fit on the same seeded data sets,
// whether its standard deviations cover the true errors, the next-pose suggestions and the outlier
// test. Data: calib::simulate_samples, 20 poses (A +-180, B +-75, C +-180), force sigma 0.1 N,
// torque sigma 0.00345 N*m (matched_torque_noise), demo tool.
#include "host-tools/lib/calib/identify.hpp"
#include "host-tools/lib/calib/joint_fit.hpp"
#include "host-tools/lib/calib/simulate.hpp"

#include <cmath>
#include <cstdio>

#include <CppUTest/TestHarness.h>

using namespace bf::calib;

namespace {

constexpr double kAngleGoalDeg = 0.05;

double angle_error(const GravityParams& got, const GravityParams& truth) {
  return std::fmax(std::fabs(got.tilt_x_deg - truth.tilt_x_deg), std::fabs(got.tilt_y_deg - truth.tilt_y_deg));
}

IdentifyOptions fast(FitMethod m) {
  IdentifyOptions o;
  o.fit = m;
  o.leave_one_out = false;
  o.suggest_poses = 0;
  return o;
}

}  // namespace

TEST_GROUP(CalibJointFit){};

TEST(CalibJointFit, JacobianMatchesFiniteDifferences) {
  GravityParams p = demo_params();
  p.tilt_x_deg = 23.0;
  p.tilt_y_deg = -17.0;  // away from zero so that every term of the angle derivatives counts
  p.sensor_abc_deg = {10, 20, -30};
  const Eigen::Matrix3d r = rot_kuka(40, -35, 120) * rot_kuka(p.sensor_abc_deg);
  const Jacobian6 j = predict_jacobian(p, r);
  const Vector12d t = to_vector(p);
  for (int k = 0; k < kParams; ++k) {
    const double h = 1e-6 * std::fmax(1.0, std::fabs(t[k]));
    Vector12d a = t, b = t;
    a[k] += h;
    b[k] -= h;
    const Vector6d d = (predict_raw_r(from_vector(a, p), r) - predict_raw_r(from_vector(b, p), r)) / (2 * h);
    CHECK_TEXT((d - j.col(k)).cwiseAbs().maxCoeff() < 1e-6 * std::fmax(1.0, d.cwiseAbs().maxCoeff()), param_label(k));
  }
  // predict_raw_r is predict_raw with the rotation given.
  CHECK((predict_raw_r(p, r) - predict_raw(p, {40, -35, 120})).cwiseAbs().maxCoeff() < 1e-12);
}

TEST(CalibJointFit, NoiseFreeDataAreReproducedExactly) {
  GravityParams truth = demo_params();
  truth.sensor_abc_deg = {30, 0, 0};
  SimOptions o;
  o.noise_n = o.noise_nm = 0;
  IdentifyOptions io;
  io.sensor_abc_deg = truth.sensor_abc_deg;
  const Identification id = identify(simulate_samples(truth, o), io);
  CHECK(id.fit == FitMethod::Joint);
  CHECK(id.converged);
  CHECK((to_vector(id.params) - to_vector(truth)).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(id.outliers.empty());  // rounding noise is below the robust scale's floor
}

// Issue 14, part 4: both base-tilt angles within 0.05 deg. Seeds 1-10, each data set fitted both
// ways. On these ten the plain fit reaches 0.05 deg in 9 (174 of seeds 1-200, `beltforce calib
// --compare-fits 200`), so the count alone does not separate the fits here; their error does: the
// joint fit's RMS angle error is about half the plain fit's, and it is within 0.025 deg far more often.
TEST(CalibJointFit, JointFitGetsTheAnglesBetterThanThePlainFit) {
  const GravityParams truth = demo_params();
  int joint_ok = 0, linear_ok = 0, joint_tight = 0, linear_tight = 0, covered_x = 0, covered_y = 0;
  double joint_sq = 0, linear_sq = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SimOptions o;
    o.seed = seed;
    const std::vector<Sample> s = simulate_samples(truth, o);
    const Identification j = identify(s, fast(FitMethod::Joint));
    const Identification l = identify(s, fast(FitMethod::Linear));
    CHECK(j.converged && j.have_stddev && !l.have_stddev);
    const double ej = angle_error(j.params, truth), el = angle_error(l.params, truth);
    joint_ok += ej <= kAngleGoalDeg ? 1 : 0;
    linear_ok += el <= kAngleGoalDeg ? 1 : 0;
    joint_tight += ej <= kAngleGoalDeg / 2 ? 1 : 0;
    linear_tight += el <= kAngleGoalDeg / 2 ? 1 : 0;
    joint_sq += ej * ej;
    linear_sq += el * el;
    covered_x += std::fabs(j.params.tilt_x_deg - truth.tilt_x_deg) <= 3 * j.stddev[kTiltX] ? 1 : 0;
    covered_y += std::fabs(j.params.tilt_y_deg - truth.tilt_y_deg) <= 3 * j.stddev[kTiltY] ? 1 : 0;
    std::printf("\nseed %2llu: largest angle error joint %.4f deg (std dev phi %.4f, varphi %.4f), linear %.4f deg",
                static_cast<unsigned long long>(seed), ej, j.stddev[kTiltX], j.stddev[kTiltY], el);
  }
  const double joint_rms = std::sqrt(joint_sq / 10), linear_rms = std::sqrt(linear_sq / 10);
  std::printf("\nboth angles within %.3f deg: joint %d of 10, linear %d of 10; within %.3f deg: joint %d, linear %d\n"
              "RMS of the larger angle error: joint %.4f deg, linear %.4f deg; joint |error| <= 3 std dev: phi %d, varphi %d of 10\n",
              kAngleGoalDeg, joint_ok, linear_ok, kAngleGoalDeg / 2, joint_tight, linear_tight, joint_rms, linear_rms, covered_x,
              covered_y);
  CHECK(joint_ok >= 9);
  CHECK(linear_ok <= joint_ok);
  CHECK(joint_tight - linear_tight >= 4);  // measured: 7 against 1
  CHECK(joint_rms <= 0.7 * linear_rms);    // measured: 0.020 against 0.038
  CHECK(covered_x >= 9);
  CHECK(covered_y >= 9);
}

TEST(CalibJointFit, StdDevsCoverEveryParametersError) {
  const GravityParams truth = demo_params();
  const Vector12d t = to_vector(truth);
  int covered = 0, total = 0;
  for (std::uint64_t seed = 11; seed <= 20; ++seed) {
    SimOptions o;
    o.seed = seed;
    const Identification j = identify(simulate_samples(truth, o), fast(FitMethod::Joint));
    const Vector12d e = (to_vector(j.params) - t).cwiseAbs();
    for (int k = 0; k < kParams; ++k, ++total) covered += e[k] <= 3 * j.stddev[k] ? 1 : 0;
    // The noise levels estimated from the linear fit are close to the simulator's.
    CHECK(std::fabs(j.noise.force_n / 0.1 - 1) < 0.3);
    CHECK(std::fabs(j.noise.torque_nm / matched_torque_noise(0.1) - 1) < 0.3);
    CHECK(j.residual_scale > 0.7 && j.residual_scale < 1.3);
  }
  std::printf("\n|error| <= 3 std dev: %d of %d (parameter, seed) pairs\n", covered, total);
  CHECK(covered >= total - 3);  // 99.7 % expected
}

TEST(CalibJointFit, GivenNoiseLevelsAreUsedAsWeights) {
  IdentifyOptions io = fast(FitMethod::Joint);
  io.force_sigma_n = 0.1;
  io.torque_sigma_nm = matched_torque_noise(0.1);
  const Identification j = identify(simulate_samples(demo_params(), SimOptions{}), io);
  CHECK_FALSE(j.noise_estimated);
  DOUBLES_EQUAL(0.1, j.noise.force_n, 0);
  CHECK(angle_error(j.params, demo_params()) <= kAngleGoalDeg);
}

TEST(CalibJointFit, SuggestedPoseShrinksTheWorstStdDev) {
  // A narrow pose set (+-30 deg): the suggestions must lower the worst relative std dev, and
  // really do when the suggested pose is measured and added.
  const GravityParams truth = demo_params();
  SimOptions o;
  o.poses = 12;
  o.a_range_deg = o.b_range_deg = o.c_range_deg = 30;
  std::vector<Sample> s = simulate_samples(truth, o);
  IdentifyOptions io = fast(FitMethod::Joint);
  io.suggest_poses = 3;
  const Identification id = identify(s, io);
  CHECK(id.worst_param >= 0);
  CHECK_EQUAL(3u, id.next_poses.size());
  const int w = id.worst_param;
  for (int k = 0; k < kParams; ++k) CHECK(id.stddev[k] / param_tolerance(k, id.params) <= id.worst_relative + 1e-12);
  CHECK(id.next_poses[0].stddev_after < 0.8 * id.stddev[w]);
  CHECK(id.next_poses[1].stddev_after <= id.next_poses[0].stddev_after);
  CHECK(id.next_poses[2].stddev_after <= id.next_poses[1].stddev_after);
  for (const auto& p : id.next_poses) {
    CHECK(std::fabs(p.abc_deg[0]) <= 180 && std::fabs(p.abc_deg[1]) <= 75 && std::fabs(p.abc_deg[2]) <= 180);
  }
  // Measure the first suggestion (with the simulator's noise) and fit again.
  SimOptions one = o;
  one.poses = 1;
  one.seed = 99;
  Sample extra = simulate_samples(truth, one).front();
  const Vector6d noise = extra.wrench - predict_raw(truth, extra.abc_deg);
  extra.abc_deg = id.next_poses[0].abc_deg;
  extra.wrench = predict_raw(truth, extra.abc_deg) + noise;
  s.push_back(extra);
  const Identification again = identify(s, fast(FitMethod::Joint));
  std::printf("\nworst: %s, std dev %.4g -> predicted %.4g, refitted %.4g %s\n", param_label(w), id.stddev[w],
              id.next_poses[0].stddev_after, again.stddev[w], param_unit(w));
  // The prediction holds up to the residual scale re-estimated with one more pose.
  CHECK(again.stddev[w] < 0.85 * id.stddev[w]);
  CHECK(std::fabs(again.stddev[w] / id.next_poses[0].stddev_after - 1) < 0.3);
}

TEST(CalibJointFit, CorruptedPoseIsNamedByItsLine) {
  const GravityParams truth = demo_params();
  for (FitMethod m : {FitMethod::Joint, FitMethod::Linear}) {
    std::vector<Sample> s = simulate_samples(truth, SimOptions{});
    for (std::size_t i = 0; i < s.size(); ++i) s[i].line = static_cast<int>(i) + 3;
    s[7].wrench[1] += 1.5;  // 15 sigma on Fy: a touched tool, or a mistyped digit
    IdentifyOptions io;
    io.fit = m;
    io.suggest_poses = 0;
    const Identification id = identify(s, io);
    CHECK(id.loo_done);
    CHECK_EQUAL(1u, id.outliers.size());
    CHECK_EQUAL(10, id.outliers[0].line);
    CHECK_EQUAL(1, id.outliers[0].component);
    CHECK(id.outliers[0].score > 8);
  }
  // A wrong orientation (C off by 3 deg: a pose taken from the wrong line of the robot's log).
  std::vector<Sample> s = simulate_samples(truth, SimOptions{});
  for (std::size_t i = 0; i < s.size(); ++i) s[i].line = static_cast<int>(i) + 3;
  s[12].abc_deg[2] += 3.0;
  const Identification id = identify(s);
  CHECK_EQUAL(1u, id.outliers.size());
  CHECK_EQUAL(15, id.outliers[0].line);
}

TEST(CalibJointFit, CleanDataFlagNoOutlier) {
  const GravityParams truth = demo_params();
  IdentifyOptions io;
  io.suggest_poses = 0;
  int flagged = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SimOptions o;
    o.seed = seed;
    flagged += static_cast<int>(identify(simulate_samples(truth, o), io).outliers.size());
  }
  CHECK_EQUAL(0, flagged);
}

TEST(CalibJointFit, LinearOptionIsThePlainFit) {
  const std::vector<Sample> s = simulate_samples(demo_params(), SimOptions{});
  const Identification l = identify(s, fast(FitMethod::Linear));
  CHECK(l.fit == FitMethod::Linear);
  CHECK_FALSE(l.have_stddev);
  CHECK(l.next_poses.empty());
  CHECK(std::fabs(l.belt_normal.mean) < 1e-9);  // the linear fit has an intercept: zero mean on its poses
  STRCMP_EQUAL("linear", fit_name(l.fit));
  STRCMP_EQUAL("joint", fit_name(FitMethod::Joint));
}
