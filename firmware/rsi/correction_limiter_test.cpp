#include "firmware/rsi/correction_limiter.hpp"

#include <array>
#include <cstdint>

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

// The limiter as first written (array staging, a loop over the axes), kept here as the reference:
// the per-cycle form in correction_limiter.cpp must give the same applied increments, flags, axes
// and state on random configurations and requests (small, clipped, far outside any limit, zero).
namespace {
std::int32_t ref_clamp(std::int32_t v, std::int32_t lim) { return v < -lim ? -lim : (v > lim ? lim : v); }
LimitResult reference_limit(const LimiterConfig& cfg, LimiterState& s, const Pose6& req) {
  const std::array<q16, 6> r{req.x, req.y, req.z, req.a, req.b, req.c};
  const std::int32_t step_mm = to_wire_units(fx::abs(cfg.max_step_mm)), step_deg = to_wire_units(fx::abs(cfg.max_step_deg));
  const std::int32_t tot_mm = to_wire_units(fx::abs(cfg.max_total_mm)), tot_deg = to_wire_units(fx::abs(cfg.max_total_deg));
  std::array<q16, 6> out{};
  LimitResult res;
  for (std::size_t i = 0; i < 6; ++i) {
    const bool lin = i < 3;
    const std::int32_t step_lim = lin ? step_mm : step_deg, total_lim = lin ? tot_mm : tot_deg;
    const q16 big = q16::from_int(2000);
    const std::int32_t want_req = to_wire_units(fx::clamp(r[i], -big, big));
    std::uint8_t flags = 0;
    std::int32_t a = ref_clamp(want_req, step_lim);
    if (a != want_req) flags |= kStepClipped;
    const std::int32_t want = s.total_units[i] + a;
    const std::int32_t got = ref_clamp(want, total_lim);
    if (got != want) {
      flags |= kTotalClipped;
      a = ref_clamp(got - s.total_units[i], step_lim);
    }
    s.total_units[i] += a;
    out[i] = q16::ratio(a, kWireScale);
    res.flags = static_cast<std::uint8_t>(res.flags | flags);
    if (flags != 0) res.axes = static_cast<std::uint8_t>(res.axes | (1U << i));
  }
  res.applied = Pose6{out[0], out[1], out[2], out[3], out[4], out[5]};
  const auto& t = s.total_units;
  s.total = Pose6{q16::ratio(t[0], kWireScale), q16::ratio(t[1], kWireScale), q16::ratio(t[2], kWireScale),
                  q16::ratio(t[3], kWireScale), q16::ratio(t[4], kWireScale), q16::ratio(t[5], kWireScale)};
  return res;
}
}  // namespace

TEST(CorrectionLimiter, SameAsTheReferenceFormOnRandomSequences) {
  std::uint32_t lcg = 99;
  const auto next = [&lcg]() { return lcg = lcg * 1664525u + 1013904223u; };
  for (int run = 0; run < 40; ++run) {
    LimiterConfig c;
    c.max_step_mm = q16::from_raw(static_cast<std::int32_t>(next() % (2u << 16)) + 7);
    c.max_total_mm = c.max_step_mm + q16::from_raw(static_cast<std::int32_t>(next() % (10u << 16)));
    c.max_step_deg = q16::from_raw(static_cast<std::int32_t>(next() % (1u << 16)) + 7);
    c.max_total_deg = c.max_step_deg + q16::from_raw(static_cast<std::int32_t>(next() % (10u << 16)));
    LimiterState fast, ref;
    for (int k = 0; k < 300; ++k) {
      std::array<q16, 6> r{};
      for (q16& v : r) {
        const std::uint32_t kind = next() % 8;
        if (kind == 0) v = q16::zero();
        else if (kind == 1) v = q16::from_raw(static_cast<std::int32_t>(next()));  // anything, up to +-32768
        else v = q16::from_raw(static_cast<std::int32_t>(next() % (3u << 16)) - (3 << 15));  // +-1.5
      }
      if (k == 150) {  // a lowered limit below the present totals: both walk back
        c.max_total_mm = c.max_step_mm;
        c.max_total_deg = c.max_step_deg;
      }
      const Pose6 req{r[0], r[1], r[2], r[3], r[4], r[5]};
      const LimitResult a = limit_correction(c, fast, req), b = reference_limit(c, ref, req);
      CHECK(a.applied == b.applied);
      CHECK_EQUAL(b.flags, a.flags);
      CHECK_EQUAL(b.axes, a.axes);
      CHECK(fast.total == ref.total);
      CHECK(fast.total_units == ref.total_units);
    }
  }
}
