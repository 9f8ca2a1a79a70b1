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

LimitResult limit_correction(const LimiterConfig& cfg, LimiterState& s, const Pose6& req) {
  const std::array<fx::q16, 6> r{req.x, req.y, req.z, req.a, req.b, req.c};
  const std::int32_t step_mm = to_wire_units(fx::abs(cfg.max_step_mm)), step_deg = to_wire_units(fx::abs(cfg.max_step_deg));
  const std::int32_t tot_mm = to_wire_units(fx::abs(cfg.max_total_mm)), tot_deg = to_wire_units(fx::abs(cfg.max_total_deg));
  std::array<fx::q16, 6> out{};
  LimitResult res;
  for (std::size_t i = 0; i < 6; ++i) {
    const bool lin = i < 3;
    const AxisResult a = limit_axis(lin ? step_mm : step_deg, lin ? tot_mm : tot_deg, s.total_units[i], request_units(r[i]));
    out[i] = from_wire_units(a.applied);
    res.flags = static_cast<std::uint8_t>(res.flags | a.flags);
    if (a.flags != 0) res.axes = static_cast<std::uint8_t>(res.axes | (1U << i));
  }
  res.applied = Pose6{out[0], out[1], out[2], out[3], out[4], out[5]};
  const auto& t = s.total_units;
  s.total = Pose6{from_wire_units(t[0]), from_wire_units(t[1]), from_wire_units(t[2]),
                  from_wire_units(t[3]), from_wire_units(t[4]), from_wire_units(t[5])};
  return res;
}

}  // namespace bf::rsi
