// Learned feedforward along the pass: iterative learning control (issue 13 part 3 d).
//
// Blades are ground in several passes over the same path. What the force loop corrected on one
// pass (the blade's deviation from nominal, the robot's repeatable path error, the cut-in at an
// edge, the profile's changing contact width) is there again on the next pass, at the same point.
// The feedback sees each of them only after the loop's delay and rejects them only partly; a
// correction learnt from the previous passes and sent `lead` cycles early removes the repeatable
// part before the force shows it. What does not repeat (grit, the belt joint, sensor noise) is
// averaged out by a learning gain below 1 and a smoothing of what is learnt.
//
// The pass clock starts at first contact (FORCE entered): the robot program feeds a fixed time
// after it. The feedforward acts and learns only once the reference ramp has reached its target:
// first contact and its ramp stay the feedback's alone. Bin i covers the clock's cycles
// [i*B, (i+1)*B) (B = bin_cycles); table[i] is the feedforward position at the bin's first cycle
// (mm along the press direction), linear in between; bins outside what was learnt hold the
// nearest learnt value, and the position sent is relative to its value when the ramp ended.
//
// Per cycle n of the clock, once the reference is reached:
//   ff(n) = table interpolated at n; the cell presses ff(n) - ff(n-1) on top of the feedback;
//   z(n)  = the feedback's own corrections summed since the reference was reached.
// Learning (P-type ILC with a phase lead and a Q filter), online: when the sample z_j = z(j*B + lead)
// arrives, bin j-1 takes
//   table[j-1] += gain * (z_{j-2} + 2 z_{j-1} + z_j) / 4          (clamped to +-limit_mm)
// The lead: the feedback's motion at n + lead is its answer to what the force met at n. The bins
// the clock has passed are never read again this pass, so the online update is the batch one.
//
// A pass that ends in RETRACT counts; a fault in FORCE, a new reference during the pass, or
// forget() discard everything learnt (a new program: the PLC writes cmd.forget_path, or changes
// F_ref or a learning parameter). Forgetting is O(1): a discarded table is never read, the next
// pass writes its bins afresh.
//
// Q formats: q16 (Q15.16) mm throughout; the gain is Q16 in [0, 1]; the interpolation's slope is a
// 32-bit division per bin (rounded; the next bin restarts exactly at its table value).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/fixed/fixed.hpp"

namespace bf::control {

using fx::q16;

inline constexpr std::uint16_t kPassBins = 1024;  // 16.4 s of pass at B = 4 and 4 ms; 49 s at 12 ms

struct PassLearningConfig {
  bool enabled = false;                      // optional: an integrator opts in (docs/controller.md)
  // Gain, bins and lead: the best of a grid (gain 0.2-0.5, B 2-8, lead 2-5) on 4 passes of the
  // bench's realistic pass, training seeds 1-20 (docs/controller.md "Learned feedforward"). A
  // higher gain or finer bins learn the grinding fluctuation and the sensing residual too, which
  // do not repeat: at 0.5 and B = 2 the passes got worse.
  q16 gain = q16::from_raw(26214);           // 0.4 (26214 / 65536 = 0.39999)
  std::uint8_t lead_cycles = 3;              // transport delay + robot lag + sensing lag (as stiffness lag_cycles)
  std::uint8_t bin_cycles = 4;               // B: 16 ms bins at 4 ms (0.32 mm of feed at 20 mm/s)
  q16 limit_mm = q16::from_int(1);           // |table| bound: far beyond a blade's deviation (0.1-0.3 mm)
  friend constexpr bool operator==(const PassLearningConfig&, const PassLearningConfig&) = default;
};

struct PassLearningState {
  std::array<q16, kPassBins> table{};
  std::uint16_t valid_lo = 0, valid_hi = 0;  // bins [lo, hi) learnt by earlier passes (read)
  std::uint16_t passes = 0;      // passes learnt since the last forget (saturates)
  // This pass:
  bool in_pass = false;          // FORCE: the clock runs from first contact
  bool reached = false;          // the reference has reached its target: feedforward and learning on
  std::uint16_t bin = 0;         // bin of the clock's cycle n (saturates at kPassBins)
  std::uint8_t phase = 0;        // n - bin * B
  std::uint16_t sample_bin = 0;  // bin of the next sample z_j (taken at cycle j * B + lead)
  std::uint16_t first_bin = 0;   // first sample's bin this pass
  bool sampled = false;          // a sample was taken this pass
  q16 ff_pos{}, slope{}, z{};    // ff(n-1), the bin's slope, the feedback's sum
  q16 z1{}, z2{};                // the last two samples z_{j-1}, z_{j-2}
};

// Discards everything learnt (and this pass's learning).
inline void forget(PassLearningState& s) {
  s.valid_lo = s.valid_hi = 0;
  s.passes = 0;
  s.in_pass = false;
}

// FORCE entered (first contact): a new pass, its clock at 0.
void begin_pass(PassLearningState& s);
// Once per FORCE cycle after the feedback: `reached` = the reference is at its target this cycle
// (false again after it was = a new reference: forget), `fb_mm` the feedback's
// correction this cycle, `apply` = the correction is sent this cycle (a fresh force sample; a held
// cycle sends nothing and the next one catches up). Returns the feedforward step to add (mm).
q16 step(const PassLearningConfig& c, PassLearningState& s, bool reached, q16 fb_mm, bool apply);
// FORCE left: `completed` (to RETRACT) counts the pass, anything else forgets.
void end_pass(PassLearningState& s, bool completed);

// gain in [0, 1], 1 <= bin_cycles, lead < 64, 0 < limit <= 5 mm.
bool valid(const PassLearningConfig& c);

}  // namespace bf::control
