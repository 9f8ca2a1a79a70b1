#include "firmware/app/cell_loop.hpp"

#include "firmware/app/cell_config_check.hpp"
#include "firmware/control/speed_gain.hpp"
#include "firmware/sensing/frames.hpp"

namespace bf::app {

CellModel prepare(const CellConfig& c) {
  CellModel m;
  const int axis = force_axis(c);
  m.axis = axis < 0 ? 2 : axis;
  m.press_sign = c.press_direction > 0 ? q16::one() : -q16::one();
  m.approach_step_mm = mm_per_cycle(c.approach_speed_mm_s, c.cycle_us);
  m.retract_step_mm = mm_per_cycle(c.retract_speed_mm_s, c.cycle_us);
  m.ramp_step_n = mm_per_cycle(c.f_ref_ramp_n_per_s, c.cycle_us);
  const sensing::Vec3& r1 = c.gravity.belt_abc_deg;
  m.belt_in_base = sensing::rot_from_kuka_abc(r1[0], r1[1], r1[2]);
  m.limiter = rsi::LimiterConfig{c.max_step_mm, c.max_step_deg, c.max_total_mm, c.max_total_deg};
  m.limiter_units = rsi::to_units(m.limiter);
  return m;
}

void init(const CellConfig& c, CellLoopState& s) {
  // Field by field: `s = CellLoopState{}` would build the learnt table (4 KiB) as a temporary on
  // the stack first (8 KiB on the MCUs). Forgetting it is O(1): its bins are never read again.
  s.sm = StateMachine{};
  control::reset(s.pid);
  control::reset(s.stiffness, c.contact_stiffness_n_per_mm);
  control::forget(s.learn);
  s.sup = SupervisorState{};
  s.limiter = rsi::LimiterState{};
  s.faults = FaultLog{};
  s.f_ref_target_n = c.f_ref_n;
  s.f_ref_now_n = q16::zero();
  s.backed_off_mm = q16::zero();
  s.total_clipped_last = false;
}

Fault restart_session(CellLoopState& s) {
  s.limiter = rsi::LimiterState{};
  s.total_clipped_last = false;
  const Verdict v = check_new_session(s.faults, s.sm.state);
  CellEvent ev{};
  if (fault_event(v, ev)) dispatch(s.sm, ev);
  return v.fault;
}

namespace {

q16 ramp_toward(q16 now, q16 target, q16 step) {
  if (now < target) return fx::min_of(now + step, target);
  if (target < now) return fx::max_of(now - step, target);
  return now;
}

struct CommandResult {
  bool accepted = false;
  bool tare = false;
};

CommandResult apply_command(const CellConfig& c, CellLoopState& s, const Command& cmd) {
  CommandResult r;
  switch (cmd.kind) {
    case CommandKind::None: return r;
    case CommandKind::Enable:
      r.accepted = dispatch(s.sm, cmd.value != q16::zero() ? CellEvent::EnableOn : CellEvent::EnableOff).accepted;
      return r;
    case CommandKind::Approach: {
      const bool was_idle = s.sm.state == CellState::Idle;
      r.accepted = dispatch(s.sm, CellEvent::Approach).accepted;
      if (r.accepted && was_idle) {
        control::reset(s.pid);
        control::reset(s.stiffness, c.contact_stiffness_n_per_mm);  // each pass finds its wheel anew
        s.sup = SupervisorState{};
      }
      return r;
    }
    case CommandKind::Retract: r.accepted = dispatch(s.sm, CellEvent::Retract).accepted; return r;
    case CommandKind::Reset:
      r.accepted = dispatch(s.sm, CellEvent::Reset).accepted;
      if (r.accepted) {
        s.faults.clear_latch();
        control::reset(s.pid);
        s.sup = SupervisorState{};
        s.backed_off_mm = q16::zero();
      }
      return r;
    case CommandKind::Tare:
      r.accepted = dispatch(s.sm, CellEvent::Tare).accepted;
      r.tare = r.accepted;
      return r;
    case CommandKind::SetForceRef:
      if (!reference_in_range(c, cmd.value)) {
        s.faults.raise(Fault::ReferenceOutOfRange);
        return r;
      }
      if (cmd.value != s.f_ref_target_n) control::forget(s.learn);  // another reference: another program
      s.f_ref_target_n = cmd.value;  // FORCE ramps to it; the others take it on entering FORCE
      r.accepted = true;
      return r;
    case CommandKind::ForgetPath:
      control::forget(s.learn);
      r.accepted = true;
      return r;
  }
  return r;
}

// Turns a belt-frame translation into the correction frame. d has one non-zero entry, d[axis] (the
// selection matrix leaves only the force axis), so R1 * d is R1's column `axis` times it: the same
// values as the full product (the other terms are exact zeros), a third of the multiplies.
sensing::Vec3 to_correction_frame(const CellConfig& c, const CellModel& m, const Pose6& pose, const sensing::Vec3& d,
                                  std::size_t axis) {
  if (c.correction_frame == CorrectionFrame::Belt) return d;
  const Rot3& r1 = m.belt_in_base;
  const sensing::Vec3 in_base{fx::mul(d[axis], r1.m[0][axis]), fx::mul(d[axis], r1.m[1][axis]), fx::mul(d[axis], r1.m[2][axis])};
  if (c.correction_frame == CorrectionFrame::Base) return in_base;
  if (c.correction_frame == CorrectionFrame::Tool) return sensing::rot_apply_transposed(sensing::rot_from_pose(pose), in_base);
  return sensing::Vec3{};
}

}  // namespace

CellOutputs step(const CellConfig& c, const CellModel& m, CellLoopState& s, const CellInputs& in) {
  CellOutputs o;

  // 0. A fault another module latched since the last cycle.
  react_to_latch(s);

  // 1. The command.
  const CommandResult cr = apply_command(c, s, in.command);
  o.command_accepted = cr.accepted;
  o.tare_requested = cr.tare;

  // 2. Supervision of what this cycle sees.
  const auto axis = static_cast<std::size_t>(m.axis);
  const q16 f_n = -(m.press_sign * in.force.belt[axis]);
  const bool fresh = in.force.health.valid && in.force.health.age_us <= c.force_max_age_us;
  o.f_normal_n = f_n;
  SupervisorInputs si;
  si.state = s.sm.state;
  si.sensor = in.force.health;
  si.normal_force_n = f_n;
  si.correction_limited = s.total_clipped_last;
  si.robot_delay_present = in.robot_delay_present;
  si.robot_delay = in.robot_delay;
  si.last_step_us = in.last_step_us;
  const Verdict v = supervise(c, s.sup, s.faults, si);
  o.fault = v.fault;
  CellEvent fev{};
  if (fault_event(v, fev)) dispatch(s.sm, fev);

  // 3. Conditions.
  if (s.sm.state == CellState::Approach && fresh && c.contact_threshold_n < f_n) {
    dispatch(s.sm, CellEvent::Contact);
    // Bumpless: start the reference at the force found and keep the approach speed as the
    // controller's integral, so the first FORCE cycle does not stop the robot.
    control::reset(s.pid);
    // The integral is in controller units (u = sum * output_unit_mm), within +-i_limit.
    control::set_integral(s.pid, fx::clamp(m.approach_step_mm / c.pid.output_unit_mm, -c.pid.i_limit, c.pid.i_limit));
    s.f_ref_now_n = f_n;
    control::begin_pass(s.learn);
  }
  // A retract is clear once it has sent retract_clear_distance_mm of motion with the force below
  // the clear force. A sample of contact (at or above the contact threshold, or none) starts the
  // distance again; one between the two pauses it: out of contact the compensated force wanders by
  // the identification residual (the paper's Fig. 2: 0.44 N), and a restart on every excursion
  // above 1 N could run a retract into the POSCORR envelope.
  const bool low_force = fresh && f_n < c.retract_clear_force_n;
  const bool touching = !fresh || !(f_n < c.contact_threshold_n);
  if (retracting(s.sm)) {
    if (touching) s.backed_off_mm = q16::zero();
    else if (low_force && !(s.backed_off_mm < c.retract_clear_distance_mm)) dispatch(s.sm, CellEvent::Clear);
  }
  if (!retracting(s.sm)) s.backed_off_mm = q16::zero();

  // 4. Motion along the force axis (mm per cycle, + = press harder).
  q16 press{};
  switch (s.sm.state) {
    case CellState::Idle: break;
    case CellState::Approach:
      press = m.approach_step_mm;
      if (fresh && c.stiffness.enabled) (void)control::observe(c.stiffness, s.stiffness, f_n, c.contact_stiffness_n_per_mm);
      break;
    case CellState::Force:
      s.f_ref_now_n = ramp_toward(s.f_ref_now_n, s.f_ref_target_n, m.ramp_step_n);
      if (fresh) {
        // The stiffness schedule: K * (nominal / L_est), from this cycle's force (1 when off).
        // It learns while the reference ramps (stiffness_estimator.hpp: closed-loop data misleads it).
        if (c.stiffness.enabled)
          s.pid.gain_scale = control::observe(c.stiffness, s.stiffness, f_n, c.contact_stiffness_n_per_mm,
                                              s.f_ref_now_n != s.f_ref_target_n);
        // The speed gain loop's limit, never above the per-cycle limit (so the controller's
        // anti-windup sees the clamp that really applies).
        o.u_limit_mm = fx::min_of(control::correction_limit(c.speed_gain, fx::abs(s.f_ref_now_n - f_n)), c.max_step_mm);
        control::update(c.pid, s.pid, s.f_ref_now_n, f_n, o.u_limit_mm, o.pid);
        if (o.pid.fc2_on && c.pid.fc2_scales_limit) o.u_limit_mm = o.u_limit_mm * o.pid.lambda_p;  // the limit FC2 applied
        if (c.stiffness.enabled) s.pid.gain_scale = control::watch_ringing(c.stiffness, s.stiffness, o.pid.e, c.contact_stiffness_n_per_mm);
        press = o.pid.u;
      }  // a stale sample: hold this cycle (the supervisor times the sensor out if it persists)
      // The learned feedforward (off by default) on top of the feedback; it learns from `press`.
      if (c.pass_learning.enabled)
        press += control::step(c.pass_learning, s.learn, s.f_ref_now_n == s.f_ref_target_n, press, fresh);
      break;
    case CellState::Retract: press = -m.retract_step_mm; break;
    case CellState::Fault:
      if (s.sm.fault_retracting) press = -m.retract_step_mm;
      break;
  }
  o.f_ref_now_n = s.f_ref_now_n;
  if (c.stiffness.enabled) control::commanded(s.stiffness, press);

  // 5. Selection matrix: the correction vector in T, one entry per axis, masked by S.
  std::array<q16, kAxes> d_t{};
  d_t[axis] = m.press_sign * press;
  for (std::size_t i = 0; i < kAxes; ++i)
    if (c.selection[i] == 0) d_t[i] = q16::zero();
  o.step_belt_mm = d_t[axis];

  // 6. Into the robot's correction frame (translations; rotations are position-controlled: 0).
  const sensing::Vec3 d = to_correction_frame(c, m, in.robot_pose, sensing::Vec3{d_t[0], d_t[1], d_t[2]}, axis);
  const Pose6 requested{d[0], d[1], d[2], q16::zero(), q16::zero(), q16::zero()};

  // 7. Per-cycle and total limits.
  const rsi::LimitResult lim = rsi::limit_correction(m.limiter_units, s.limiter, requested);
  o.rkorr = lim.applied;
  o.limit_flags = lim.flags;
  if (retracting(s.sm) && low_force) s.backed_off_mm += fx::abs(m.press_sign * press);
  const bool total_clipped = (lim.flags & rsi::kTotalClipped) != 0;
  s.total_clipped_last = total_clipped && (s.sm.state == CellState::Approach || s.sm.state == CellState::Force);
  // A retract that runs into the envelope cannot back off further: stop there.
  if (total_clipped && retracting(s.sm)) {
    if (s.sm.state == CellState::Retract) {
      s.faults.raise(Fault::CorrectionLimit);
      dispatch(s.sm, CellEvent::FaultHold);
      o.fault = Fault::CorrectionLimit;
    } else {
      dispatch(s.sm, CellEvent::Clear);
    }
  }

  // A pass ends when FORCE does: into RETRACT it counts, into FAULT what was learnt is discarded.
  if (s.learn.in_pass && s.sm.state != CellState::Force) control::end_pass(s.learn, s.sm.state == CellState::Retract);

  o.state = s.sm.state;
  o.correcting = correcting(s.sm);
  o.stop = s.sm.state == CellState::Fault && !s.sm.fault_retracting;
  return o;
}

Fault on_rsi_gap(const CellConfig& c, CellLoopState& s, std::uint32_t cycles_missing) {
  const Verdict v = check_rsi_gap(c, s.faults, s.sm.state, cycles_missing);
  CellEvent ev{};
  if (fault_event(v, ev)) dispatch(s.sm, ev);
  return v.fault;
}

bool react_to_latch(CellLoopState& s) {
  const Fault f = s.faults.latched();
  if (f == Fault::None || s.sm.state == CellState::Fault) return false;
  const FaultInfo* info = fault_info(f);
  if (info == nullptr || info->reaction == Reaction::Count) return false;
  return dispatch(s.sm, info->reaction == Reaction::Retract ? CellEvent::FaultRetract : CellEvent::FaultHold).accepted;
}

bool command(const CellConfig& c, CellLoopState& s, const Command& cmd, bool* tare) {
  const CommandResult r = apply_command(c, s, cmd);
  if (tare != nullptr) *tare = r.tare;
  return r.accepted;
}

}  // namespace bf::app
