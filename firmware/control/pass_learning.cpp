#include "firmware/control/pass_learning.hpp"

namespace bf::control {

namespace {

bool learnt(const PassLearningState& s) { return s.passes > 0 && s.valid_lo < s.valid_hi; }
bool in_learnt(const PassLearningState& s, std::uint16_t b) { return learnt(s) && s.valid_lo <= b && b < s.valid_hi; }

// The feedforward position at the clock's present cycle: the table interpolated inside what was
// learnt, the nearest learnt value outside it. At a bin's first cycle (or `new_slope`) it takes the
// bin's slope (32-bit division, rounded; the next bin restarts at its table value exactly).
q16 feedforward_at(const PassLearningConfig& c, PassLearningState& s, bool new_slope = false) {
  if (!learnt(s)) return q16::zero();
  if (s.bin < s.valid_lo) return s.table[s.valid_lo];
  if (s.bin + 1u >= s.valid_hi) return s.table[s.valid_hi - 1u];
  const q16 here = s.table[s.bin];
  if (s.phase == 0 || new_slope) {
    const std::int64_t d = std::int64_t{s.table[s.bin + 1u].raw()} - here.raw();
    s.slope = q16::from_raw(fx::detail::sat32(fx::detail::div_round(d, c.bin_cycles)));
  }
  return here + s.slope * static_cast<std::int32_t>(s.phase);
}

// Sample z_j taken (j = s.sample_bin): bin j-1 learns from the smoothed z_{j-2}, z_{j-1}, z_j (the
// pass's first sample stands in for the one before it). A bin no earlier pass learnt starts from 0.
void learn_from_sample(const PassLearningConfig& c, PassLearningState& s, q16 zj) {
  const std::uint16_t j = s.sample_bin;
  if (!s.sampled) {
    s.sampled = true;
    s.first_bin = j;
    s.z1 = s.z2 = zj;
    return;
  }
  const auto b = static_cast<std::uint16_t>(j - 1u);
  const std::int64_t sum = std::int64_t{s.z2.raw()} + 2 * std::int64_t{s.z1.raw()} + zj.raw();
  const q16 smooth = q16::from_raw(fx::detail::sat32(fx::detail::shr_round(sum, 2)));
  const q16 base = in_learnt(s, b) ? s.table[b] : q16::zero();
  s.table[b] = fx::clamp(base + c.gain * smooth, -c.limit_mm, c.limit_mm);
  s.z2 = s.z1;
  s.z1 = zj;
}

}  // namespace

void begin_pass(PassLearningState& s) {
  s.in_pass = true;
  s.reached = false;
  s.sampled = false;
  s.bin = 0;
  s.phase = 0;
}

q16 step(const PassLearningConfig& c, PassLearningState& s, bool reached, q16 fb_mm, bool apply) {
  if (!c.enabled || !s.in_pass) return q16::zero();
  q16 ff_step{};
  const bool start = !s.reached && reached;
  if (start) {  // the ramp's end: feedforward and learning from here
    s.reached = true;
    s.z = q16::zero();
    // The first sample: the first j with j * B + lead at or after this cycle.
    const std::int32_t from = std::int32_t{s.bin} * c.bin_cycles + s.phase - c.lead_cycles;
    s.sample_bin = static_cast<std::uint16_t>(from <= 0 ? 0 : (from + c.bin_cycles - 1) / c.bin_cycles);
  } else if (s.reached && !reached) {
    forget(s);  // a new reference mid-pass: another program
    return q16::zero();
  }

  if (s.reached) {
    // Feedforward: this cycle's position, sent as the step from the last one sent (positions are
    // relative to the ramp's end: no jump there; it takes this bin's slope mid-bin too).
    const q16 target = feedforward_at(c, s, start);
    if (start) s.ff_pos = target;
    if (apply) {
      ff_step = target - s.ff_pos;
      s.ff_pos = target;
    }
    // Learning: the feedback's corrections since the ramp's end, sampled once per bin, `lead` late.
    s.z += fb_mm;
    const std::uint32_t n = std::uint32_t{s.bin} * c.bin_cycles + s.phase;
    // (the clock stops at the last bin: a pass longer than the table learns no further)
    if (s.bin < kPassBins - 1u && s.sample_bin < kPassBins && n == std::uint32_t{s.sample_bin} * c.bin_cycles + c.lead_cycles) {
      learn_from_sample(c, s, s.z);
      ++s.sample_bin;
    }
  }

  if (++s.phase >= c.bin_cycles) {
    s.phase = 0;
    if (s.bin < kPassBins - 1u) ++s.bin;
  }
  return ff_step;
}

void end_pass(PassLearningState& s, bool completed) {
  if (!s.in_pass) return;
  if (!completed) {
    forget(s);
    return;
  }
  // Bins first_bin .. sample_bin - 2 were learnt this pass.
  if (s.sampled && s.sample_bin >= s.first_bin + 2u) {
    const std::uint16_t lo = s.first_bin, hi = static_cast<std::uint16_t>(s.sample_bin - 1u);
    const bool overlap = learnt(s) && lo < s.valid_hi && s.valid_lo < hi;
    s.valid_lo = overlap && s.valid_lo < lo ? s.valid_lo : lo;
    s.valid_hi = overlap && hi < s.valid_hi ? s.valid_hi : hi;
    if (s.passes < 0xFFFFu) ++s.passes;
  }
  s.in_pass = false;
}

bool valid(const PassLearningConfig& c) {
  return !(c.gain < q16::zero()) && !(q16::one() < c.gain) && c.bin_cycles >= 1u && c.lead_cycles < 64u &&
         q16::zero() < c.limit_mm && !(q16::from_int(5) < c.limit_mm);
}

}  // namespace bf::control
