#include "host-tools/lib/cell_sim/pass_program.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace bf::cellsim {

CycleObservation observe(const app::CellOutputs& out) {
  CycleObservation c;
  c.state = out.state;
  c.fault = out.fault;
  c.f_meas = out.f_normal_n.to_double();
  c.f_ref_now = out.f_ref_now_n.to_double();
  c.correction_mm = out.step_belt_mm.to_double();
  c.u_limit_mm = out.u_limit_mm.to_double();
  c.has_gains = true;
  c.kp = out.pid.gains.kp.to_double();
  c.ki = out.pid.gains.ki.to_double();
  c.kd = out.pid.gains.kd.to_double();
  c.dkp = out.pid.dkp.to_double();
  c.dki = out.pid.dki.to_double();
  c.dkd = out.pid.dkd.to_double();
  c.lambda_p = out.pid.lambda_p.to_double();
  c.lambda_d = out.pid.lambda_d.to_double();
  c.fc2_on = out.pid.fc2_on ? 1 : 0;
  return c;
}

PassProgram::PassProgram(const Scenario& sc, const BladeProfile& profile, RunResult& res, bool enable)
    : sc_(sc), profile_(profile), res_(res), enable_(enable) {
  t_max_ = 8.0 + profile.length_mm() / sc.feed_speed_mm_s + sc.dwell_s;
  dt_ = sc.cycle_ms / 1000.0;
  RunMetrics& m = res_.metrics;
  m.band_min = m.true_min = 1e9;
  m.band_max = m.true_max = -1e9;
}

double PassProgram::b_deg() const { return sc_.presentation_b_deg + profile_.at(s_).normal_deg; }

app::Command PassProgram::command() {
  app::Command cmd{};
  if (enable_ && phase_ == Phase::Start && t_ == 0.0) cmd = {app::CommandKind::Enable, fx::q16::one()};
  if (phase_ == Phase::Start && t_ >= 0.05) {
    cmd = {app::CommandKind::Approach, {}};
    phase_ = Phase::Approaching;
  }
  if (phase_ == Phase::Feed && s_ >= profile_.length_mm()) {
    cmd = {app::CommandKind::Retract, {}};
    phase_ = Phase::Retracting;
  }
  return cmd;
}

void PassProgram::record(const CycleObservation& c, ProcessModel& process) {
  RunMetrics& m = res_.metrics;
  m.max_step_us = std::max(m.max_step_us, c.step_us);
  if (c.late) ++m.late_packets;
  if (c.fault != Fault::None) {
    ++m.fault_count;
    if (m.first_fault == "none") {
      const auto* info = fault_info(c.fault);
      m.first_fault = info ? std::string(info->name) : std::to_string(static_cast<int>(c.fault));
    }
  }
  if (phase_ == Phase::Approaching && c.state == app::CellState::Force) {
    phase_ = Phase::Dwell;
    t_contact_ = t_;
  }
  if (phase_ == Phase::Dwell) {
    peak_before_feed_ = std::max(peak_before_feed_, c.f_true);
    if (t_ - t_contact_ >= sc_.f_ref_n / sc_.f_ref_ramp_n_s + sc_.dwell_s) phase_ = Phase::Feed;
  }
  if (phase_ == Phase::Retracting && c.state == app::CellState::Idle) {
    phase_ = Phase::Done;
    m.completed = true;
  }
  if (c.state == app::CellState::Fault && phase_ != Phase::Done) phase_ = Phase::Retracting;

  const double f_meas = c.f_meas;
  if (t_contact_ >= 0 && phase_ != Phase::Approaching) {
    if (std::fabs(f_meas - sc_.f_ref_n) > 0.05 * sc_.f_ref_n) settle_candidate_ = -1;
    else if (settle_candidate_ < 0) settle_candidate_ = t_;
  }
  if (phase_ == Phase::Feed) {
    if (first_feed_) {
      m.settle_s = settle_candidate_ >= 0 ? settle_candidate_ - t_contact_ : -1;
      first_feed_ = false;
    }
    process.add_removal_sample(s_, c.f_true, dt_);
    // The error against the reference the cell is holding now: the scenario's F_ref unless a
    // scenario write changed it (then the firmware's ramped reference); out of FORCE, and in real
    // time (the ramped reference is not in the telemetry: NaN), the scenario's.
    const bool force = c.state == app::CellState::Force;
    const double ref = force && std::isfinite(c.f_ref_now) ? c.f_ref_now : sc_.f_ref_n;
    const double e = f_meas - ref;
    if (force) feed_force_.push_back({t_, f_meas, ref});
    sum_sq_ += e * e;
    ++n_feed_;
    m.max_abs_error = std::max(m.max_abs_error, std::fabs(e));
    m.band_min = std::min(m.band_min, f_meas);
    m.band_max = std::max(m.band_max, f_meas);
    m.true_min = std::min(m.true_min, c.f_true);
    m.true_max = std::max(m.true_max, c.f_true);
    s_ += sc_.feed_speed_mm_s * dt_;
  }
  res_.trace.push_back({t_, s_, static_cast<int>(c.state), c.f_ref_now, f_meas, c.f_true, c.correction_mm, c.u_limit_mm, c.kp,
                        c.ki, c.kd, c.dkp, c.dki, c.dkd, c.lambda_p, c.lambda_d, c.fc2_on, static_cast<int>(c.fault)});
  t_ += dt_;
}

void PassProgram::finish(ProcessModel& process) {
  RunMetrics& m = res_.metrics;
  m.sim_s = t_;
  m.overshoot_pct = std::max(0.0, (peak_before_feed_ - sc_.f_ref_n) / sc_.f_ref_n * 100.0);
  if (n_feed_ > 0) m.rms_error = std::sqrt(sum_sq_ / n_feed_);
  if (!feed_force_.empty()) {  // the feed's last second in FORCE: where the pass has settled
    const double t_end = feed_force_.back().t;
    double sum = 0;
    int n = 0;
    double t_first = t_end;
    for (auto it = feed_force_.rbegin(); it != feed_force_.rend() && it->t > t_end - 1.0 + 1e-9; ++it, ++n) {
      sum += it->f_meas;
      t_first = it->t;
    }
    m.last_second_mean_n = sum / n;
    m.last_second_ref_n = feed_force_.back().f_ref;
    m.last_second_window_s = t_end - t_first + dt_;
  }
  // Removal along the pass, leaving out one contact length at each end (entry/exit of the patch).
  res_.removal = process.removal_profile(sc_.contact_length_mm, profile_.length_mm() - sc_.contact_length_mm, 0.1);
  m.removal_expected_mm = process.expected_removal_mm();
  if (!res_.removal.empty()) {
    double sum = 0, mad = 0;
    m.removal_min_mm = 1e9;
    m.removal_max_mm = -1e9;
    for (const auto& [ss, d] : res_.removal) {
      sum += d;
      mad += std::fabs(d - m.removal_expected_mm);
      m.removal_min_mm = std::min(m.removal_min_mm, d);
      m.removal_max_mm = std::max(m.removal_max_mm, d);
    }
    m.removal_mean_mm = sum / static_cast<double>(res_.removal.size());
    m.removal_mean_error_pct = std::fabs(m.removal_mean_mm - m.removal_expected_mm) / m.removal_expected_mm * 100;
    m.removal_mad_pct = mad / static_cast<double>(res_.removal.size()) / m.removal_expected_mm * 100;
  }
}

}  // namespace bf::cellsim
