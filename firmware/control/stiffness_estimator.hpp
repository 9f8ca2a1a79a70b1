// Online estimate of the contact stiffness L (N/mm) and the gain schedule it gives (issue part 3 b).
//
// The loop gain is K * L: gains designed for a nominal wheel (15 N/mm) are four times too hot on a
// 60 N/mm one (the delayed loop rings) and three times too cold on a 5 N/mm one (slow). The cell
// knows what it commanded (the correction it sent, mm) and measures what that did to the force:
//     L_raw = dF / dz,  dF = F[k] - F[k-W],  dz = z[k-D] - z[k-D-W]
// over a window of W cycles, with the commanded motion z shifted by D cycles (transport delay +
// the robot's and the sensing lags: the force answers the command that late). A sample counts only
// when the excitation is large enough to be above noise and disturbances — |dz| >= min_dz and
// |dF| >= min_df with the same sign (a correction that cancels a surface change moves z with no dF:
// closed-loop data like that would read as a soft wheel, so it is not used) — and is clamped to
// [min, max] before a first-order low-pass that starts from the nominal; both ends of the window
// must be in contact (F >= min_force: motion through free space before the touch would read as a
// soft wheel).
//
// The schedule multiplies Kp, Ki, Kd by  gain_scale = nominal / L_est, so K * L_est stays what the
// gains were designed (and stability-checked: loop_margin.hpp) for at the nominal stiffness; by
// default only where L_est > nominal (raise_gains below).
//
// Q formats: q16 everywhere; the divisions are 32-bit (one SDIV on the Cortex-M7): dF in Q16
// shifted by 8 over dz in Q16 gives L in Q8, nominal (Q16 << 8) over L_est in Q8 gives the scale in Q16.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/fixed/fixed.hpp"

namespace bf::control {

using fx::q16;

inline constexpr std::uint8_t kStiffnessHistory = 32;  // cycles of (F, z) kept: W + D < this

struct StiffnessEstimatorConfig {
  bool enabled = true;  // the product default (docs/controller.md: the sweep over 5-60 N/mm)
  q16 min_n_per_mm = q16::from_int(2);       // clamp of every sample and of the estimate
  q16 max_n_per_mm = q16::from_int(120);
  std::uint8_t window_cycles = 16;           // W: 64 ms (a 20 N/s reference ramp: 1.3 N)
  std::uint8_t lag_cycles = 3;               // D: delay + lags in cycles
  q16 min_dz_mm = q16::from_raw(655);        // 0.01 mm of commanded motion over the window (0.6 N at 60 N/mm)
  q16 min_df_n = q16::from_raw(32768);       // 0.5 N over the window: well below the ramp's 1.3 N (a
                                             // threshold near it keeps only the noisy-high samples)
  q16 min_force_n = q16::from_int(1);        // both ends of the window in contact (no free-space motion in dz)
  q16 alpha = q16::from_raw(1966);           // low-pass weight of a new sample (0.03: ~33 samples;
                                             // issue 13's tuning, docs/controller.md)
  // Off (the default): the schedule only cools the gains on a contact stiffer than the nominal
  // (gain_scale <= 1); a softer reading leaves them as designed. First contact is made at the
  // blade's edge, where part of the patch is on the blade: there the wheel reads softer than along
  // the pass (the bench's realistic pass: 10.5 against 15 N/mm), and gains raised for it are too
  // hot once the whole patch bears. On: the gains also rise on a softer contact (a cell whose
  // first contact is on the full patch; docs/controller.md).
  bool raise_gains = false;
  // On: in steady FORCE (learn == false) a sample that reads stiffer than the estimate still counts
  // (off, the default: nothing is learnt there). It catches the full patch after a first contact
  // at the edge, but closed-loop samples read stiff whenever the surface moves against the
  // correction, so the estimate ratchets up on a wavy blade (docs/controller.md "Tuning").
  bool rise_in_force = false;
  // The ringing watch (watch_ringing): large errors that keep changing sign, faster than a surface
  // or a cut-in makes them, say the loop is hotter than the estimate: the estimate rises by
  // ring_raise (from at least the nominal), the gains cool. Each sign change of an error beyond
  // ring_error_n adds ring_step to a counter that falls by one per cycle; above ring_limit it fires
  // and restarts. Defaults (12, 40): a change every 2 cycles fires after 5 changes, every 4 cycles
  // after 6; changes 12 or more cycles apart never add up (a blade's deviation changes sign every
  // 30 cycles or more at 60 mm/s). Found with the bench's training seeds (docs/controller.md).
  // ring_limit 0: off.
  q16 ring_error_n = q16::from_raw(98304);   // 1.5 N: the quality band (FC2's switch)
  std::uint8_t ring_step = 12;
  std::uint8_t ring_limit = 40;
  q16 ring_raise = q16::from_raw(98304);     // x1.5 per firing
};

struct StiffnessEstimatorState {
  std::array<q16, kStiffnessHistory> f{}, z{};  // ring: newest at head
  std::uint8_t head = 0, count = 0;
  q16 z_cmd{};                                  // commanded motion so far (mm, + = pressing)
  q16 estimate{};                               // L_est, N/mm
  q16 gain_scale = q16::one();                  // nominal / L_est
  std::uint16_t samples = 0;                    // accepted samples since reset
  std::uint8_t ring = 0;                        // the ringing watch's counter
  bool ring_neg = false;                        // sign of the last large error
  std::uint8_t ring_fired = 0;                  // times the watch raised the estimate (saturates)
};

// `nominal`: the stiffness the gains were designed for (the cell's contact_stiffness_n_per_mm).
// Starts from the nominal stiffness (scale 1) with an empty history.
void reset(StiffnessEstimatorState& s, q16 nominal);

// One cycle, with the force measured now (N). Returns the gain scale to use this cycle (1 when
// disabled). Then commanded() with the correction sent this cycle (mm, + = pressing).
// `learn`: whether this cycle's sample may be used in full (otherwise only a stiffer reading, when
// rise_in_force). The cell learns while its reference ramps
// (first contact, F_ref changes): there the motion is the reference's, not the disturbance
// rejection's. In steady grinding the corrections cancel surface and process changes, and dF/dz
// of such closed-loop data reads the wheel as softer than it is (the feed of a 60 N/mm pass drove
// the estimate to 25 N/mm in the cell simulation and the gains with it).
q16 observe(const StiffnessEstimatorConfig& c, StiffnessEstimatorState& s, q16 f_n, q16 nominal, bool learn = true);
// Inline: the cell calls it every cycle in APPROACH and FORCE (the full step's budget is tight).
inline void commanded(StiffnessEstimatorState& s, q16 press_mm) { s.z_cmd += press_mm; }
// The ringing watch, once per FORCE cycle with that cycle's force error e = F_ref - F (N). Returns
// the gain scale to use from the next cycle (raised estimate, cooler gains, when it fires).
q16 watch_ringing(const StiffnessEstimatorConfig& c, StiffnessEstimatorState& s, q16 e, q16 nominal);

// Structural validation: 0 < min <= nominal <= max <= 127 N/mm, W >= 1 and W + D < history,
// thresholds positive (|dz| >= 1/256 mm), alpha in (0, 1].
bool valid(const StiffnessEstimatorConfig& c, q16 nominal);

}  // namespace bf::control
