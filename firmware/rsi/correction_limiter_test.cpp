#include "firmware/rsi/correction_limiter.hpp"

#include "firmware/rsi/rsi_number.hpp"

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
  CHECK(out.applied == s.total);
  CHECK_EQUAL(0, out.flags);
  const Pose6 want{from_wire_units(1000), from_wire_units(-2000), from_wire_units(3000), from_wire_units(500), from_wire_units(-500), q16::zero()};
  CHECK(s.total == want);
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
  CHECK(to_wire_units(out.applied.z) == 1000);
  CHECK(s.total.z == 5_q16);
  CHECK_EQUAL(kTotalClipped, out.flags);
  out = limit_correction(c, s, Pose6{0_q16, 0_q16, 9_q16, 0_q16, 0_q16, 0_q16});
  CHECK(out.applied.z == q16::zero());
  CHECK_EQUAL(kStepClipped | kTotalClipped, out.flags);
  // Coming back is always allowed.
  out = limit_correction(c, s, Pose6{0_q16, 0_q16, -0.3_q16, 0_q16, 0_q16, 0_q16});
  CHECK(to_wire_units(out.applied.z) == -3000);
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
  s.total_units[2] = 50000;  // 5 mm sent, then the limit is lowered to 2 mm
  LimiterConfig c{};
  c.max_total_mm = 2_q16;
  const LimitResult out = limit_correction(c, s, Pose6{});
  CHECK(to_wire_units(out.applied.z) == -5000);  // not -3 mm in one cycle
  CHECK(s.total.z == 4.5_q16);
  CHECK(out.flags & kTotalClipped);
}

TEST(CorrectionLimiter, TotalIsWhatTheRobotSumsFromTheWire) {
  // 0.01 mm is not a q16 value (655 raw = 0.0099945); the robot reads "0.0100" every cycle. The
  // limiter counts what is sent, so the 500th increment lands exactly on 5.0000 and the 501st is 0.
  LimiterState s;
  const LimiterConfig c{};
  std::int64_t robot_sum_units = 0;
  LimitResult out;
  for (int k = 0; k < 501; ++k) {
    out = limit_correction(c, s, Pose6{0_q16, 0_q16, 0.01_q16, 0_q16, 0_q16, -0.00004_q16});
    robot_sum_units += to_wire_units(out.applied.z);
    CHECK_EQUAL(0, to_wire_units(out.applied.c));  // below the wire's resolution: nothing sent
  }
  CHECK_EQUAL(50000, robot_sum_units);
  CHECK_EQUAL(50000, s.total_units[2]);
  CHECK_EQUAL(0, to_wire_units(out.applied.z));
  CHECK_EQUAL(kTotalClipped, out.flags);
}

TEST(CorrectionLimiter, WireUnitsRoundTripThroughQ16) {
  for (std::int32_t u = -60000; u <= 60000; ++u) {
    if (to_wire_units(from_wire_units(u)) != u) FAIL("wire units do not round-trip");
  }
}
