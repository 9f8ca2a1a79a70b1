#include "firmware/rsi/correction_limiter.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::rsi;
using namespace bf::fx::literals;
using fx::q16;

TEST_GROUP(CorrectionLimiter){};

TEST(CorrectionLimiter, DefaultsMatchPoscorrAndAreValid) {
  const LimiterConfig c{};
  CHECK(c.max_total_mm == 5_q16);
  CHECK(c.max_total_deg == 5_q16);
  CHECK(valid(c));
  LimiterConfig bad = c;
  bad.max_step_mm = 6_q16;
  CHECK_FALSE(valid(bad));
  bad = c;
  bad.max_total_deg = q16::zero();
  CHECK_FALSE(valid(bad));
  bad = c;
  bad.max_step_mm = -0.1_q16;
  CHECK_FALSE(valid(bad));
}

TEST(CorrectionLimiter, SmallIncrementsPassUnchanged) {
  LimiterState s;
  const Pose6 r{0.1_q16, -0.2_q16, 0.3_q16, 0.05_q16, -0.05_q16, 0_q16};
  const LimitResult out = limit_correction(LimiterConfig{}, s, r);
  CHECK(out.applied == r);
  CHECK_EQUAL(0, out.flags);
  CHECK(s.total == r);
}

TEST(CorrectionLimiter, PerCycleStepIsClamped) {
  LimiterState s;
  const LimitResult out = limit_correction(LimiterConfig{}, s, Pose6{2_q16, -2_q16, 0_q16, 1_q16, 0_q16, 0_q16});
  CHECK(out.applied.x == 0.5_q16);
  CHECK(out.applied.y == -0.5_q16);
  CHECK(out.applied.a == 0.1_q16);
  CHECK_EQUAL(kStepClipped, out.flags);
  CHECK_EQUAL(0x0B, out.axes);  // X, Y, A
}

TEST(CorrectionLimiter, TotalStopsExactlyAtTheEnvelope) {
  LimiterState s;
  const LimiterConfig c{};
  LimitResult out;
  for (int k = 0; k < 9; ++k) out = limit_correction(c, s, Pose6{0_q16, 0_q16, 0.5_q16, 0_q16, 0_q16, 0_q16});
  CHECK(s.total.z == 4.5_q16);
  CHECK_EQUAL(0, out.flags);
  out = limit_correction(c, s, Pose6{0_q16, 0_q16, 0.4_q16, 0_q16, 0_q16, 0_q16});
  CHECK(s.total.z == 4.9_q16);
  out = limit_correction(c, s, Pose6{0_q16, 0_q16, 0.4_q16, 0_q16, 0_q16, 0_q16});
  CHECK(out.applied.z == 5_q16 - 4.9_q16);
  CHECK(s.total.z == 5_q16);
  CHECK_EQUAL(kTotalClipped, out.flags);
  out = limit_correction(c, s, Pose6{0_q16, 0_q16, 9_q16, 0_q16, 0_q16, 0_q16});
  CHECK(out.applied.z == q16::zero());
  CHECK_EQUAL(kStepClipped | kTotalClipped, out.flags);
  // Coming back is always allowed.
  out = limit_correction(c, s, Pose6{0_q16, 0_q16, -0.3_q16, 0_q16, 0_q16, 0_q16});
  CHECK(out.applied.z == -0.3_q16);
  CHECK_EQUAL(0, out.flags);
}

TEST(CorrectionLimiter, SaturatedRequestsNeverOverflow) {
  LimiterState s;
  const LimiterConfig c{};
  for (int k = 0; k < 100; ++k) {
    const LimitResult out = limit_correction(c, s, Pose6{q16::max(), q16::min(), q16::max(), q16::min(), q16::max(), q16::min()});
    CHECK(fx::abs(out.applied.x) <= c.max_step_mm);
    CHECK(fx::abs(out.applied.a) <= c.max_step_deg);
  }
  CHECK(s.total.x == 5_q16);
  CHECK(s.total.y == -5_q16);
  CHECK(s.total.c == -5_q16);
}

TEST(CorrectionLimiter, LoweredLimitWalksBackWithoutAJump) {
  LimiterState s;
  s.total.z = 5_q16;
  LimiterConfig c{};
  c.max_total_mm = 2_q16;
  const LimitResult out = limit_correction(c, s, Pose6{});
  CHECK(out.applied.z == -0.5_q16);  // not -3 in one cycle
  CHECK(s.total.z == 4.5_q16);
  CHECK(out.flags & kTotalClipped);
}
