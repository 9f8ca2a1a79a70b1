#include "firmware/control/stiffness_estimator.hpp"

namespace bf::control {

namespace {
constexpr std::uint8_t at(std::uint8_t head, std::uint8_t back) {
  return static_cast<std::uint8_t>((head + kStiffnessHistory - back) % kStiffnessHistory);
}

// The stiffness the gains are scheduled for: the estimate, by default never below the nominal
// (raise_gains off: the schedule only cools).
q16 scheduled_stiffness(const StiffnessEstimatorConfig& c, const StiffnessEstimatorState& s, q16 nominal) {
  return c.raise_gains ? s.estimate : fx::max_of(s.estimate, nominal);
}

// nominal / L in Q16, L = scheduled_stiffness: nominal (<= 127 N/mm: Q16 << 8 fits) over L in Q8,
// one 32-bit division.
q16 schedule(const StiffnessEstimatorConfig& c, const StiffnessEstimatorState& s, q16 nominal) {
  const std::int32_t nom = fx::min_of(nominal, q16::from_int(127)).raw() << 8;
  const q16 l_sched = scheduled_stiffness(c, s, nominal);
  const std::int32_t est = l_sched.raw() >> 8 > 0 ? l_sched.raw() >> 8 : 1;
  return q16::from_raw(nom / est);
}
}  // namespace

void reset(StiffnessEstimatorState& s, q16 nominal) {
  s = StiffnessEstimatorState{};
  s.estimate = nominal;
}

q16 observe(const StiffnessEstimatorConfig& c, StiffnessEstimatorState& s, q16 f_n, q16 nominal, bool learn) {
  if (!c.enabled) return q16::one();
  s.head = at(s.head, kStiffnessHistory - 1);  // head + 1
  s.f[s.head] = f_n;
  s.z[s.head] = s.z_cmd;
  const unsigned need = unsigned{c.window_cycles} + c.lag_cycles + 1u;
  if (s.count < need) {
    ++s.count;
    return s.gain_scale;
  }
  if (!learn && !c.rise_in_force) return s.gain_scale;
  const q16 f_then = s.f[at(s.head, c.window_cycles)];
  if (f_then < c.min_force_n || f_n < c.min_force_n) return s.gain_scale;
  const q16 df = f_n - f_then;
  const q16 dz = s.z[at(s.head, c.lag_cycles)] - s.z[at(s.head, static_cast<std::uint8_t>(c.window_cycles + c.lag_cycles))];
  const bool excited = !(fx::abs(dz) < c.min_dz_mm) && !(fx::abs(df) < c.min_df_n) &&
                       ((df.raw() < 0) == (dz.raw() < 0));
  if (!excited) return s.gain_scale;
  // L = dF / dz in Q8 by one 32-bit division: |dF| is clamped to 127 N (Q16 << 8 fits in 31 bits).
  const std::int32_t df_raw = fx::abs(fx::clamp(df, q16::from_int(-127), q16::from_int(127))).raw();
  const std::int32_t dz_raw = fx::abs(dz).raw();
  const std::int32_t l_q8 = (df_raw << 8) / dz_raw;  // <= 2^31 / 2^8 with dz >= 1/256 mm: the shift below fits
  const q16 raw = fx::clamp(q16::from_raw(fx::detail::sat32(std::int64_t{l_q8} << 8)), c.min_n_per_mm, c.max_n_per_mm);
  // Steady FORCE (rise_in_force only, off by default): only a stiffer reading counts there. Closed-
  // loop samples read both soft and stiff, so this one-sided use ratchets (docs/controller.md).
  if (!learn && raw < s.estimate) return s.gain_scale;
  s.estimate = fx::clamp(s.estimate + c.alpha * (raw - s.estimate), c.min_n_per_mm, c.max_n_per_mm);
  if (s.samples < 0xFFFF) ++s.samples;
  s.gain_scale = schedule(c, s, nominal);
  return s.gain_scale;
}

q16 watch_ringing(const StiffnessEstimatorConfig& c, StiffnessEstimatorState& s, q16 e, q16 nominal) {
  if (c.ring_limit == 0) return s.gain_scale;
  if (c.ring_error_n < fx::abs(e)) {
    const bool neg = e.raw() < 0;
    if (neg != s.ring_neg) {
      s.ring_neg = neg;
      s.ring = static_cast<std::uint8_t>(s.ring + c.ring_step > 255 ? 255 : s.ring + c.ring_step);
    }
  }
  if (s.ring > 0) --s.ring;
  if (s.ring <= c.ring_limit) return s.gain_scale;
  s.ring = 0;
  if (s.ring_fired < 0xFF) ++s.ring_fired;
  // The estimate may sit below the nominal (a first contact at the edge): the loop rang at the
  // gains as scheduled, so the rise starts from what they were scheduled for.
  s.estimate = fx::min_of(scheduled_stiffness(c, s, nominal) * c.ring_raise, c.max_n_per_mm);
  s.gain_scale = schedule(c, s, nominal);
  return s.gain_scale;
}

bool valid(const StiffnessEstimatorConfig& c, q16 nominal) {
  if (!(q16::zero() < c.min_n_per_mm) || nominal < c.min_n_per_mm || c.max_n_per_mm < nominal) return false;
  if (q16::from_int(127) < c.max_n_per_mm) return false;  // the Q8 divisions above
  if (c.window_cycles == 0 || unsigned{c.window_cycles} + c.lag_cycles + 1u >= kStiffnessHistory) return false;
  if (c.min_dz_mm < q16::from_raw(256) || !(q16::zero() < c.min_df_n)) return false;
  return q16::zero() < c.alpha && !(q16::one() < c.alpha);
}

}  // namespace bf::control
