#include "firmware/app/cell_config_check.hpp"

#include "firmware/control/loop_margin.hpp"
#include "firmware/control/stability.hpp"

namespace bf::app {

int force_axis(const CellConfig& c) {
  int axis = -1;
  for (std::size_t i = 0; i < kAxes; ++i) {
    if (c.selection[i] > 1) return -1;
    if (c.selection[i] == 0) continue;
    if (i >= 3 || axis >= 0) return -1;  // torque control, or more than one force axis
    axis = static_cast<int>(i);
  }
  return axis;
}

Fault validate(const CellConfig& c) {
  const q16 zero = q16::zero();
  if (!control::valid(c.pid) || !control::valid(c.speed_gain)) return Fault::InvalidParameter;
  if (c.cycle_us != 4000 && c.cycle_us != 12000) return Fault::InvalidParameter;
  if (c.pid.tc_us != c.cycle_us || c.speed_gain.tc_us != c.cycle_us) return Fault::InvalidParameter;
  if (force_axis(c) < 0) return Fault::InvalidParameter;
  if (c.press_direction != 1 && c.press_direction != -1) return Fault::InvalidParameter;
  if (sensing::validate(c.gravity) != Fault::None) return Fault::InvalidParameter;
  if (!sensing::ati::validate(c.ati)) return Fault::InvalidParameter;
  if (static_cast<std::uint8_t>(c.correction_frame) > static_cast<std::uint8_t>(CorrectionFrame::Belt))
    return Fault::InvalidParameter;
  // The session detector counts in the cell's cycle (Cell and beltforced set it so). A gap or jump
  // limit below the packets-missing limit would call a short gap while correcting a new session
  // before RsiPacketsMissing could name it (both Hold, but the wrong fault and a zeroed total).
  {
    rsi::SessionConfig sc = c.rsi.session;
    sc.cycle_us = c.cycle_us;
    if (!rsi::valid(sc)) return Fault::InvalidParameter;
    if (sc.gap_cycles < c.rsi_missing_limit_cycles || sc.jump_cycles < c.rsi_missing_limit_cycles)
      return Fault::InvalidParameter;
  }

  // Forces: 0 <= min < max < limit; the contact band sits inside the working range.
  if (c.working_range_min_n < zero || !(c.working_range_min_n < c.working_range_max_n)) return Fault::InvalidParameter;
  if (!(c.working_range_max_n < c.force_limit_n)) return Fault::InvalidParameter;
  if (!(zero < c.contact_threshold_n) || !(c.contact_threshold_n < c.working_range_max_n)) return Fault::InvalidParameter;
  if (c.retract_clear_force_n < zero || c.contact_threshold_n < c.retract_clear_force_n) return Fault::InvalidParameter;
  if (!(zero < c.f_ref_ramp_n_per_s)) return Fault::InvalidParameter;

  // Motion: positive speeds and limits; approach and retract steps fit the per-cycle limit.
  if (!(zero < c.approach_speed_mm_s) || !(zero < c.retract_speed_mm_s)) return Fault::InvalidParameter;
  if (c.retract_clear_distance_mm < zero) return Fault::InvalidParameter;
  if (!(zero < c.max_step_mm) || !(zero < c.max_step_deg)) return Fault::InvalidParameter;
  if (!(zero < c.max_total_mm) || !(zero < c.max_total_deg)) return Fault::InvalidParameter;
  if (c.max_total_mm < c.max_step_mm || c.max_total_deg < c.max_step_deg) return Fault::InvalidParameter;
  if (c.max_total_mm > q16::from_int(1000) || c.max_total_deg > q16::from_int(180)) return Fault::InvalidParameter;
  // Approach and retract must fit in one cycle's step (else the limiter would silently slow them).
  if (mm_per_cycle(c.approach_speed_mm_s, c.cycle_us) > c.max_step_mm ||
      mm_per_cycle(c.retract_speed_mm_s, c.cycle_us) > c.max_step_mm)
    return Fault::InvalidParameter;

  // Timing.
  if (c.force_max_age_us == 0 || c.sensor_timeout_us < c.force_max_age_us) return Fault::InvalidParameter;
  if (c.rsi_missing_limit_cycles == 0 || c.contact_lost_cycles == 0 || c.step_budget_us == 0)
    return Fault::InvalidParameter;

  // Stability margin in [0, 1), stiffness positive, then eq. 21.
  if (!(zero < c.contact_stiffness_n_per_mm)) return Fault::InvalidParameter;
  if (c.stability_margin < zero || !(c.stability_margin < q16::one())) return Fault::InvalidParameter;
  if (!control::check_stability(c.pid, c.contact_stiffness_n_per_mm, c.stability_margin).stable)
    return Fault::UnstableGains;
  // The delay-aware margin (eq. 21 ignores the delay: necessary, not sufficient). With the
  // stiffness schedule on, K L_est stays K L_nominal, so the nominal stiffness is the one to judge.
  if (c.delay_cycles < 1 || c.delay_cycles > control::kMaxDelayCycles || c.robot_lag_us > 1000000 || c.sensing_lag_us > 1000000)
    return Fault::InvalidParameter;
  if (!control::valid(c.stiffness, c.contact_stiffness_n_per_mm) && c.stiffness.enabled) return Fault::InvalidParameter;
  if (!control::valid(c.pass_learning)) return Fault::InvalidParameter;
  if (!control::check_loop_margin(c.pid, loop_model(c), c.stability_margin).stable) return Fault::UnstableGains;

  if (!reference_in_range(c, c.f_ref_n)) return Fault::ReferenceOutOfRange;
  return Fault::None;
}

}  // namespace bf::app
