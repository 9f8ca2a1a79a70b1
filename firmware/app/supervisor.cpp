#include "firmware/app/supervisor.hpp"

namespace bf::app {

namespace {
bool active(CellState s) { return s == CellState::Approach || s == CellState::Force || s == CellState::Retract; }

int rank(Reaction r) { return r == Reaction::Retract ? 2 : (r == Reaction::Hold ? 1 : 0); }

void raise(FaultLog& log, Verdict& v, Fault f) {
  const Reaction r = log.raise(f);
  // The first latching fault decides (as in FaultLog); later ones in the same cycle are counted.
  if (rank(v.reaction) > 0) return;
  if (rank(r) > 0 || v.fault == Fault::None) {
    v.reaction = r;
    v.fault = f;
  }
}
}  // namespace

Verdict supervise(const CellConfig& c, SupervisorState& s, FaultLog& log, const SupervisorInputs& in) {
  Verdict v;
  if (in.state == CellState::Fault) {  // latched already: only count what is always counted
    if (in.last_step_us > c.step_budget_us) raise(log, v, Fault::LoopOverrun);
    return v;
  }
  if (in.state == CellState::Idle) {
    s.delay_base_set = false;
    s.below_contact_cycles = 0;
  }

  const bool fresh = in.sensor.valid && in.sensor.age_us <= c.force_max_age_us;
  if (active(in.state)) {
    if (!in.sensor.valid || in.sensor.age_us > c.sensor_timeout_us) raise(log, v, Fault::SensorTimeout);
    if (in.sensor.valid && (in.sensor.status & kAtiCriticalStatusMask) != 0) raise(log, v, Fault::SensorCriticalStatus);
    if (in.sensor.valid && in.sensor.saturated) raise(log, v, Fault::GageSaturated);
  }
  if (fresh && fx::abs(in.normal_force_n) > c.force_limit_n) raise(log, v, Fault::ForceAboveLimit);
  if (in.correction_limited && (in.state == CellState::Approach || in.state == CellState::Force))
    raise(log, v, Fault::CorrectionLimit);

  if (active(in.state) && in.robot_delay_present) {
    if (!s.delay_base_set) {
      s.delay_base_set = true;
      s.delay_base = in.robot_delay;
    }
    // The counter may restart with a new RSI session: take a lower value as the new base.
    if (in.robot_delay < s.delay_base) s.delay_base = in.robot_delay;
    if (in.robot_delay - s.delay_base > c.rsi_late_limit) raise(log, v, Fault::RsiLate);
  }

  if (in.state == CellState::Force && fresh && in.normal_force_n < c.contact_threshold_n) {
    if (++s.below_contact_cycles >= c.contact_lost_cycles) {
      raise(log, v, Fault::ContactLost);
      s.below_contact_cycles = 0;
    }
  } else {
    s.below_contact_cycles = 0;
  }

  if (in.last_step_us > c.step_budget_us) raise(log, v, Fault::LoopOverrun);
  return v;
}

Verdict check_rsi_gap(const CellConfig& c, FaultLog& log, CellState state, std::uint32_t cycles_missing) {
  Verdict v;
  if (!active(state) || cycles_missing <= c.rsi_missing_limit_cycles) return v;
  v.reaction = log.raise(Fault::RsiPacketsMissing);
  v.fault = Fault::RsiPacketsMissing;
  return v;
}

Verdict check_new_session(FaultLog& log, CellState state) {
  Verdict v;
  if (!active(state)) return v;
  v.reaction = log.raise(Fault::RsiSessionRestarted);
  v.fault = Fault::RsiSessionRestarted;
  return v;
}

bool fault_event(const Verdict& v, CellEvent& ev) {
  if (v.reaction == Reaction::Retract) ev = CellEvent::FaultRetract;
  else if (v.reaction == Reaction::Hold) ev = CellEvent::FaultHold;
  else return false;
  return true;
}

}  // namespace bf::app
