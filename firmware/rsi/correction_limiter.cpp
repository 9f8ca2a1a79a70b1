#include "firmware/rsi/correction_limiter.hpp"

#include "firmware/rsi/rsi_number.hpp"

namespace bf::rsi {
namespace {

constexpr std::int32_t clamp_i(std::int32_t v, std::int32_t lim) { return v < -lim ? -lim : (v > lim ? lim : v); }

struct AxisResult {
  std::int32_t applied;
  std::uint8_t flags;
};

// Units: 1e-4. |total| <= 1e7 and |step| <= 1e7 (valid() bounds), so no sum overflows int32.
AxisResult limit_axis(std::int32_t step_lim, std::int32_t total_lim, std::int32_t& total, std::int32_t req) {
  std::uint8_t flags = 0;
  std::int32_t a = clamp_i(req, step_lim);
  if (a != req) flags |= kStepClipped;
  const std::int32_t want = total + a;
  const std::int32_t got = clamp_i(want, total_lim);
  if (got != want) {
    flags |= kTotalClipped;
    // Normally this lands the total exactly on the limit. After a limit was lowered below the
    // present total it walks back no faster than max_step: the limiter never makes a jump.
    a = clamp_i(got - total, step_lim);
  }
  total += a;
  return {a, flags};
}

// A request far outside any limit: clamp before converting so the int32 units cannot overflow.
std::int32_t request_units(fx::q16 r) {
  const fx::q16 big = fx::q16::from_int(2000);
  return to_wire_units(fx::clamp(r, -big, big));
}

}  // namespace

bool valid(const LimiterConfig& c) {
  const fx::q16 z = fx::q16::zero();
  return to_wire_units(c.max_step_mm) > 0 && to_wire_units(c.max_step_deg) > 0 && c.max_total_mm > z &&
         c.max_total_deg > z && c.max_step_mm <= c.max_total_mm && c.max_step_deg <= c.max_total_deg &&
         c.max_total_mm <= fx::q16::from_int(1000) && c.max_total_deg <= fx::q16::from_int(180);
}

// One axis, written straight into the result and the state (no staging arrays: the cell calls this
// every RSI cycle, and the copies cost as much as the arithmetic on the Cortex-M7).
[[gnu::always_inline]] inline void limit_one(std::int32_t step_lim, std::int32_t total_lim, std::int32_t& total_units,
                                             fx::q16 req, fx::q16& applied, fx::q16& total, std::uint8_t axis_bit,
                                             LimitResult& res) {
  const AxisResult a = limit_axis(step_lim, total_lim, total_units, req == fx::q16::zero() ? 0 : request_units(req));
  applied = from_wire_units(a.applied);
  total = from_wire_units(total_units);
  if (a.flags != 0) {
    res.flags = static_cast<std::uint8_t>(res.flags | a.flags);
    res.axes = static_cast<std::uint8_t>(res.axes | axis_bit);
  }
}

LimitResult limit_correction(const LimiterConfig& cfg, LimiterState& s, const Pose6& req) {
  return limit_correction(to_units(cfg), s, req);
}

LimitResult limit_correction(const LimiterUnits& lim, LimiterState& s, const Pose6& req) {
  const std::int32_t step_mm = lim.step_mm, step_deg = lim.step_deg, tot_mm = lim.total_mm, tot_deg = lim.total_deg;
  LimitResult res;
  auto& t = s.total_units;
  limit_one(step_mm, tot_mm, t[0], req.x, res.applied.x, s.total.x, 1U << 0, res);
  limit_one(step_mm, tot_mm, t[1], req.y, res.applied.y, s.total.y, 1U << 1, res);
  limit_one(step_mm, tot_mm, t[2], req.z, res.applied.z, s.total.z, 1U << 2, res);
  limit_one(step_deg, tot_deg, t[3], req.a, res.applied.a, s.total.a, 1U << 3, res);
  limit_one(step_deg, tot_deg, t[4], req.b, res.applied.b, s.total.b, 1U << 4, res);
  limit_one(step_deg, tot_deg, t[5], req.c, res.applied.c, s.total.c, 1U << 5, res);
  return res;
}

}  // namespace bf::rsi
