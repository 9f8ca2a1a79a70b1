#include "firmware/control/stability.hpp"

namespace bf::control {

namespace {
// Largest singleton the rule table actually uses (an unused term cannot be produced).
q16 max_used(const FuzzyOutput& o) {
  q16 m = q16::min();
  for (const auto& row : o.rules)
    for (auto t : row) m = fx::max_of(m, o.singletons[static_cast<std::size_t>(t)]);
  return m;
}
}  // namespace

q16 max_effective_kp(const FuzzyPidConfig& c) {
  q16 k = c.base.kp;
  if (c.mode != TuningMode::FixedGain) {
    const q16 dkp = max_used(c.dkp);
    if (c.mode == TuningMode::Dual && dkp > q16::zero()) k = c.base.kp + max_used(c.lambda_p) * dkp;
    else k = c.base.kp + dkp;
  }
  return fx::clamp(k, c.gain_min.kp, c.gain_max.kp);
}

StabilityVerdict check_stability(const FuzzyPidConfig& c, q16 stiffness_n_per_mm, q16 margin) {
  StabilityVerdict v;
  v.kp_eff_max = max_effective_kp(c);
  const q16 l = stiffness_n_per_mm * c.output_unit_mm;  // N per output unit
  if (l <= q16::zero()) return v;
  v.bound = q16::from_int(2) / l;
  v.ratio = v.kp_eff_max / v.bound;
  // Decided exactly in 64 bits (K L is Q32), not on the rounded ratio; strict as eq. 21: K L = 2 is
  // a pole on the unit circle, an undamped oscillation.
  const std::int64_t kl = std::int64_t{v.kp_eff_max.raw()} * l.raw();
  const std::int64_t limit = (std::int64_t{2} * (q16::one() - margin).raw()) << 16;
  v.stable = kl < limit;
  return v;
}

}  // namespace bf::control
