#include "firmware/control/speed_gain.hpp"

#include "firmware/control/period.hpp"

namespace bf::control {

q16 correction_limit(const SpeedGainConfig& c, q16 abs_e, q16* lambda_out) {
  const q16 lambda = c.enabled ? infer1(c.lambda_v, fuzzify(c.abs_e, fx::abs(abs_e))) : q16::one();
  if (lambda_out != nullptr) *lambda_out = lambda;
  // v (mm/s) * tc (s), tc as Q0.32: a multiply and shifts, no division.
  const std::int64_t per_cycle_raw =
      fx::detail::shr_round(fx::detail::mul64(c.v_base_mm_s.raw(), period_seconds_q32_i32(c.tc_us)), 32);
  const q16 base = q16::from_raw(fx::detail::sat32(per_cycle_raw));
  return base * lambda;
}

bool valid(const SpeedGainConfig& c) {
  FuzzyAxis probe{};
  if (!probe.set_points(c.abs_e.points) || probe.inv_gap != c.abs_e.inv_gap) return false;
  if (c.abs_e.points[0] != q16::zero()) return false;
  for (auto l : c.lambda_v)
    if (l < q16::one() || q16::from_int(10) < l) return false;
  return c.v_base_mm_s > q16::zero() && c.tc_us > 0 && c.tc_us <= 100000;
}

}  // namespace bf::control
