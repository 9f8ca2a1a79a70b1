#include "firmware/rsi/correction_limiter.hpp"

#include <array>

namespace bf::rsi {
namespace {

struct AxisResult {
  fx::q16 applied;
  std::uint8_t flags;
};

AxisResult limit_axis(fx::q16 step_lim, fx::q16 total_lim, fx::q16& total, fx::q16 req) {
  std::uint8_t flags = 0;
  fx::q16 a = fx::clamp(req, -step_lim, step_lim);
  if (a != req) flags |= kStepClipped;
  const fx::q16 want = total + a;
  const fx::q16 got = fx::clamp(want, -total_lim, total_lim);
  if (got != want) {
    flags |= kTotalClipped;
    // Normally this lands the total exactly on the limit. After a limit was lowered below the
    // present total it walks back no faster than max_step: the limiter never makes a jump.
    a = fx::clamp(got - total, -step_lim, step_lim);
  }
  total += a;
  return {a, flags};
}

}  // namespace

bool valid(const LimiterConfig& c) {
  const fx::q16 z = fx::q16::zero();
  return c.max_step_mm > z && c.max_step_deg > z && c.max_total_mm > z && c.max_total_deg > z &&
         c.max_step_mm <= c.max_total_mm && c.max_step_deg <= c.max_total_deg &&
         c.max_total_mm <= fx::q16::from_int(1000) && c.max_total_deg <= fx::q16::from_int(180);
}

LimitResult limit_correction(const LimiterConfig& cfg, LimiterState& s, const Pose6& req) {
  std::array<fx::q16*, 6> tot{&s.total.x, &s.total.y, &s.total.z, &s.total.a, &s.total.b, &s.total.c};
  const std::array<fx::q16, 6> r{req.x, req.y, req.z, req.a, req.b, req.c};
  std::array<fx::q16, 6> out{};
  LimitResult res;
  for (std::size_t i = 0; i < 6; ++i) {
    const bool lin = i < 3;
    const AxisResult a = limit_axis(lin ? cfg.max_step_mm : cfg.max_step_deg, lin ? cfg.max_total_mm : cfg.max_total_deg,
                                    *tot[i], r[i]);
    out[i] = a.applied;
    res.flags = static_cast<std::uint8_t>(res.flags | a.flags);
    if (a.flags != 0) res.axes = static_cast<std::uint8_t>(res.axes | (1U << i));
  }
  res.applied = Pose6{out[0], out[1], out[2], out[3], out[4], out[5]};
  return res;
}

}  // namespace bf::rsi
