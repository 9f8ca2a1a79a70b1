#include "firmware/control/fuzzy.hpp"

namespace bf::control {

Membership fuzzify(const FuzzyAxis& axis, q16 x) {
  const auto& p = axis.points;
  if (x <= p[0]) return {0, q30::zero()};
  if (x >= p[kTerms - 1]) return {static_cast<std::uint8_t>(kTerms - 2), q30::from_raw(q30::one_raw)};
  // The segment: the largest i in 0..5 with p[i] <= x (p[0] < x < p[6] here), by a three-step
  // binary search instead of a walk from NB (the same i; 3 compares instead of up to 5).
  std::size_t i = x >= p[3] ? 3 : 0;
  if (x >= p[i + 2]) i += 2;
  if (x >= p[i + 1]) i += 1;
  // w = (x - p[i]) / gap: Q16 * (Q30 / 2^kInvShift) -> Q30 needs a shift of 16 - kInvShift.
  // 0 <= x - p[i] < gap <= INT32_MAX (set_points): a 32-bit difference and one SMULL.
  const std::int32_t d = x.raw() - p[i].raw();
  std::int64_t w = fx::detail::shr_round(fx::detail::mul64(d, axis.inv_gap[i].raw()), 16 - FuzzyAxis::kInvShift);
  if (w > q30::one_raw) w = q30::one_raw;
  return {static_cast<std::uint8_t>(i), q30::from_raw(static_cast<std::int32_t>(w))};
}

namespace {
// a + (b - a) * w, w in [0, 1]: the two-term weighted average with weights (1-w, w).
// Forced inline: it is the inner step of every inference (3 per output); GCC's heuristics left it
// out of line, which cost ~160 instructions per full controller step (scripts/callgrind-step.sh).
[[gnu::always_inline]] inline q16 lerp(q16 a, q16 b, q30 w) { return a + fx::mul(b - a, w); }
}  // namespace

q16 infer(const FuzzyOutput& out, const Membership& e, const Membership& ec) { return infer(out, fire(e, ec)); }

q16 infer1(const std::array<q16, kTerms>& singletons, const Membership& x) {
  return lerp(singletons[x.lo], singletons[x.lo + 1u], x.w);
}

}  // namespace bf::control
