#include "firmware/sensing/ati_driver.hpp"

namespace bf::sensing::ati {

bool validate(const AtiDriverConfig& c) {
  if (c.base_id > kMaxBaseId || c.baud_code > 15 || c.calibration_slot >= kCalibrationSlots) return false;
  if (c.poll_period_ns < min_poll_period_ns(c.baud_code)) return false;
  if (c.response_timeout_ns == 0 || c.startup_attempts == 0 || c.lost_after == 0) return false;
  if (force_unit_to_newton(c.units_before_3_7.force).den == 0) return false;
  if (torque_unit_to_newton_metre(c.units_before_3_7.torque).den == 0) return false;
  return c.bias.samples > 0 && c.bias.samples <= kMaxBiasSamples;
}

namespace {

struct StepShape {
  Op request;
  Op first_response;
  std::uint8_t frames;
  std::uint8_t dlc;
};

}  // namespace

void AtiDriverCore::start(std::uint64_t now_ns) {
  outstanding_ = false;
  want_send_ = false;
  capture_.cancel();
  if (!validate(cfg_)) {
    log_.raise(Fault::InvalidParameter);
    state_ = AtiState::Failed;
    restart_at_ = UINT64_MAX;  // a bad configuration does not heal by waiting
    return;
  }
  state_ = AtiState::Startup;
  raw_cal_ = RawCalibration{};
  board_ = BoardInfo{};
  begin_step(Step::Version);
  (void)now_ns;
}

void AtiDriverCore::begin_step(Step s) {
  step_ = s;
  attempts_ = 0;
  frames_got_ = 0;
  want_send_ = true;
  outstanding_ = false;
  poisoned_ = false;
}

static StepShape shape_of(std::uint8_t step, std::uint8_t slot) {
  (void)slot;
  switch (step) {
    case 0: return {Op::FirmwareVersion, Op::FirmwareVersion, 1, 4};
    case 1: return {Op::SetCalibration, Op::SetCalibration, 1, 1};
    case 8: return {Op::SerialNumber, Op::SerialNumber, 1, 8};
    case 9: return {Op::CountsPerUnit, Op::CountsPerUnit, 1, 8};
    case 10: return {Op::UnitCodes, Op::UnitCodes, 1, 2};
    case 12: return {Op::SetBaseId, Op::SetBaseId, 1, 0};
    case 13: return {Op::SetBaud, Op::SetBaud, 1, 0};
    default: return {Op::MatrixRow, Op::MatrixRow, 3, 8};  // steps 2..7
  }
}

hal::CanFrame AtiDriverCore::step_request() const {
  const auto s = static_cast<std::uint8_t>(step_);
  const StepShape sh = shape_of(s, cfg_.calibration_slot);
  if (step_ == Step::SetCal) return request(cfg_.base_id, Op::SetCalibration, cfg_.calibration_slot);
  if (step_ == Step::SetBase) return request(cfg_.base_id, Op::SetBaseId, new_base_);
  if (step_ == Step::SetBaud) return request(cfg_.base_id, Op::SetBaud, new_baud_);
  if (sh.request == Op::MatrixRow) return request(cfg_.base_id, Op::MatrixRow, static_cast<std::uint8_t>(s - 2));
  return request(cfg_.base_id, sh.request);
}

void AtiDriverCore::fail_attempt(std::uint64_t now_ns) {
  outstanding_ = false;
  poisoned_ = false;
  frames_got_ = 0;
  if (++attempts_ >= cfg_.startup_attempts) {
    log_.raise(Fault::SensorStartupFailed);
    state_ = AtiState::Failed;
    restart_at_ = now_ns + cfg_.restart_interval_ns;
    return;
  }
  want_send_ = true;
}

void AtiDriverCore::advance_step(std::uint64_t now_ns) {
  auto next = static_cast<Step>(static_cast<std::uint8_t>(step_) + 1);
  if (next == Step::Commissioned) {
    outstanding_ = false;
    state_ = AtiState::Commissioned;  // stays here: the new settings need a power cycle and a new config
    return;
  }
  if (step_ == Step::SetBase) {
    begin_step(next);
    return;
  }
  if (next == Step::Counts && !board_.version.at_least(3, 7)) {
    // Older firmware answers neither request: every Mini45 calibration uses 1e6 counts per unit.
    raw_cal_.counts = CountsPerUnit{};
    raw_cal_.units = cfg_.units_before_3_7;
    next = Step::Done;
  }
  if (next != Step::Done) {
    begin_step(next);
    return;
  }
  outstanding_ = false;
  board_.counts = raw_cal_.counts;
  board_.units = raw_cal_.units;
  if (prepare_calibration(raw_cal_, cal_) != CalibrationError::None) {
    log_.raise(Fault::SensorStartupFailed);
    state_ = AtiState::Failed;
    restart_at_ = now_ns + cfg_.restart_interval_ns;
    return;
  }
  enter_running(now_ns);
}

void AtiDriverCore::enter_running(std::uint64_t now_ns) {
  state_ = AtiState::Running;
  ++stats_.startups;
  outstanding_ = false;
  next_poll_ = now_ns;
  consecutive_failures_ = 0;
  last_answer_ns_ = now_ns;
  // prev_warn_ and prev_watchdog_ survive a restart: a status bit the board keeps set is counted
  // once and restarts once, not in a loop.
  same_count_ = 0;
  stuck_ = false;
}

void AtiDriverCore::on_frame(const hal::CanFrame& f, std::uint64_t now_ns) {
  // Another board's traffic (the acceptance filter normally keeps it out) is none of our business.
  if (f.extended || base_of(f.id) != cfg_.base_id || f.id > 0x7FFu) return;
  // A 0-byte frame on the SG ID is a request (ours or another master's), never an answer.
  if (opcode_of(f.id) == static_cast<std::uint8_t>(Op::ReadSg) && f.dlc == 0 && !f.rtr) return;
  if (state_ == AtiState::Startup || state_ == AtiState::Commissioning) on_startup_frame(f, now_ns);
  else if (state_ == AtiState::Running) on_sg_frame(f, now_ns);
}

void AtiDriverCore::on_startup_frame(const hal::CanFrame& f, std::uint64_t now_ns) {
  const std::uint8_t op = opcode_of(f.id);
  if (op == static_cast<std::uint8_t>(Op::ReadSg) || op == static_cast<std::uint8_t>(Op::SgFrame2)) return;  // stale SG answer
  if (!outstanding_ || poisoned_) return;  // late, or the rest of an answer already rejected
  const StepShape sh = shape_of(static_cast<std::uint8_t>(step_), cfg_.calibration_slot);
  const auto first = static_cast<std::uint8_t>(sh.first_response);
  const bool related = op >= first && op < first + sh.frames;
  if (!related) {
    log_.raise(Fault::SensorBadFrame);  // an answer to nothing we asked
    return;
  }
  if (op != first + frames_got_) {
    log_.raise(Fault::SensorFrameOrder);
    poisoned_ = true;  // wait out the timeout so the rest of this answer drains, then retry
    return;
  }
  if (f.rtr || f.dlc != sh.dlc) {
    log_.raise(Fault::SensorBadFrame);
    poisoned_ = true;
    return;
  }
  switch (step_) {
    case Step::Version: board_.version = parse_version(f); break;
    case Step::SetCal:
      if (f.data[0] != cfg_.calibration_slot) {
        log_.raise(Fault::SensorBadFrame);
        poisoned_ = true;
        return;
      }
      break;
    case Step::Serial:
      for (std::size_t i = 0; i < 8; ++i) board_.serial[i] = static_cast<char>(f.data[i]);
      board_.serial[8] = '\0';
      break;
    case Step::Counts: raw_cal_.counts = parse_counts(f); break;
    case Step::Units: raw_cal_.units = parse_units(f); break;
    case Step::SetBase:
    case Step::SetBaud: break;  // a 0-byte acknowledgement
    case Step::Done:
    case Step::Commissioned: return;  // no request is outstanding in these steps
    default: {
      const auto row = static_cast<std::size_t>(static_cast<std::uint8_t>(step_) - 2);
      const FloatPair p = parse_matrix_frame(f);
      raw_cal_.matrix_bits[row][2u * frames_got_] = p.first;
      raw_cal_.matrix_bits[row][2u * frames_got_ + 1u] = p.second;
      break;
    }
  }
  if (++frames_got_ == sh.frames) advance_step(now_ns);
}

void AtiDriverCore::on_sg_frame(const hal::CanFrame& f, std::uint64_t now_ns) {
  const std::uint8_t op = opcode_of(f.id);
  const bool is_f1 = op == static_cast<std::uint8_t>(Op::ReadSg);
  const bool is_f2 = op == static_cast<std::uint8_t>(Op::SgFrame2);
  if ((!is_f1 && !is_f2) || !outstanding_) {
    log_.raise(Fault::SensorBadFrame);  // unexpected opcode, or an answer after its timeout
    return;
  }
  if (poisoned_) {
    have_f1_ = have_f1_ || is_f1;
    have_f2_ = have_f2_ || is_f2;
    if (have_f1_ && have_f2_) end_transaction(now_ns);
    return;
  }
  if (is_f1) {
    if (have_f1_) {
      log_.raise(Fault::SensorFrameOrder);  // a second frame 1
      poisoned_ = true;
    } else if (f.rtr || f.dlc != 8) {
      log_.raise(Fault::SensorBadFrame);
      poisoned_ = true;
    } else {
      f1_ = parse_sg1(f);
    }
    have_f1_ = true;
    return;
  }
  if (!have_f1_) {
    log_.raise(Fault::SensorFrameOrder);  // frame 2 before frame 1
    poisoned_ = true;
    have_f2_ = true;
    return;
  }
  have_f2_ = true;
  if (f.rtr || f.dlc != 6) {
    log_.raise(Fault::SensorBadFrame);
    poisoned_ = true;
    end_transaction(now_ns);
    return;
  }
  f2_ = parse_sg2(f);
  deliver(now_ns);
}

void AtiDriverCore::deliver(std::uint64_t now_ns) {
  AtiSample s;
  s.gages = reorder(f1_, f2_);
  s.status = f1_.status;
  s.t_ns = now_ns;
  s.trusted = true;

  const std::uint16_t crit = s.status & status::kCritical;
  if (crit != 0) {
    log_.raise(Fault::SensorCriticalStatus);
    s.trusted = false;
  }
  std::uint16_t warn = static_cast<std::uint16_t>(s.status & ~status::kCritical);
  if (crit != 0) warn = static_cast<std::uint16_t>(warn & ~status::kAnyError);  // bit 15 just echoes the critical bit
  if ((warn & ~prev_warn_) != 0) log_.raise(Fault::SensorStatusWarning);
  prev_warn_ = warn;

  for (const std::int16_t g : s.gages)
    if (g == kGageMax || g == kGageMin) {
      log_.raise(Fault::GageSaturated);
      s.trusted = false;
      break;
    }

  if (cfg_.stuck_samples > 0) {
    if (s.gages == prev_gages_) {
      if (same_count_ < UINT32_MAX) ++same_count_;
    } else {
      same_count_ = 0;
      stuck_ = false;
    }
    // same_count_ repeats == same_count_ + 1 identical samples in a row.
    if (!stuck_ && same_count_ + 1u >= cfg_.stuck_samples) {
      log_.raise(Fault::SensorStuck);
      stuck_ = true;
    }
    if (stuck_) s.trusted = false;
    prev_gages_ = s.gages;
  }

  s.wrench = gages_to_wrench(cal_, s.gages, bias_);
  s.tared = bias_.captured;
  s.seq = stats_.samples++;
  if (!s.trusted) ++stats_.untrusted;
  if (s.trusted && capture_.busy()) {
    GageBias b;
    if (capture_.add(s.gages, b)) bias_ = b;
  }
  push(s);
  outstanding_ = false;
  consecutive_failures_ = 0;
  last_answer_ns_ = now_ns;

  const bool watchdog = (s.status & status::kWatchdogReset) != 0;
  if (watchdog && !prev_watchdog_ && cfg_.calibration_slot != 0) start(now_ns);  // board rebooted into slot 0
  prev_watchdog_ = watchdog;
}

void AtiDriverCore::end_transaction(std::uint64_t now_ns) {
  outstanding_ = false;
  ++stats_.dropped;
  if (consecutive_failures_ < 0xFFFFu) ++consecutive_failures_;  // saturates: a long timeout counts on
  if (consecutive_failures_ >= cfg_.lost_after && now_ns - last_answer_ns_ >= cfg_.lost_timeout_ns) {
    log_.raise(Fault::SensorTimeout);
    state_ = AtiState::Lost;
    restart_at_ = now_ns + cfg_.restart_interval_ns;
  }
}

bool AtiDriverCore::next_tx(std::uint64_t now_ns, hal::CanFrame& out) {
  if ((state_ == AtiState::Failed || state_ == AtiState::Lost) && now_ns >= restart_at_) start(now_ns);

  if (state_ == AtiState::Startup || state_ == AtiState::Commissioning) {
    if (outstanding_ && now_ns - sent_at_ >= cfg_.response_timeout_ns) fail_attempt(now_ns);
    if ((state_ != AtiState::Startup && state_ != AtiState::Commissioning) || !want_send_) return false;
    out = step_request();
    want_send_ = false;
    outstanding_ = true;
    poisoned_ = false;
    frames_got_ = 0;
    sent_at_ = now_ns;
    return true;
  }

  if (state_ != AtiState::Running) return false;
  if (outstanding_ && now_ns - sent_at_ >= cfg_.response_timeout_ns) {
    // Nothing at all: the sensor was silent. Frame 1 alone: its partner never came (unpaired).
    if (!have_f1_ && !have_f2_ && !poisoned_) log_.raise(Fault::SensorNoAnswer);
    else if (!poisoned_) log_.raise(Fault::SensorBadFrame);
    end_transaction(now_ns);
    if (state_ != AtiState::Running) return false;
  }
  if (outstanding_ || now_ns < next_poll_) return false;
  out = request(cfg_.base_id, Op::ReadSg);
  outstanding_ = true;
  have_f1_ = have_f2_ = poisoned_ = false;
  sent_at_ = now_ns;
  ++stats_.requests;
  next_poll_ += cfg_.poll_period_ns;
  if (next_poll_ <= now_ns) next_poll_ = now_ns + cfg_.poll_period_ns;  // fell behind: re-phase, no burst
  return true;
}

bool AtiDriverCore::commission(std::uint8_t new_base, std::uint8_t new_baud, std::uint64_t now_ns) {
  (void)now_ns;
  if (new_base > kMaxBaseId || new_baud > 15 || state_ == AtiState::Startup || state_ == AtiState::Commissioning) {
    log_.raise(Fault::InvalidParameter);
    return false;
  }
  capture_.cancel();
  new_base_ = new_base;
  new_baud_ = new_baud;
  state_ = AtiState::Commissioning;
  begin_step(Step::SetBase);
  return true;
}

void AtiDriverCore::tx_refused() {
  if (state_ == AtiState::Startup || state_ == AtiState::Commissioning) {
    want_send_ = true;
    outstanding_ = false;
  } else if (state_ == AtiState::Running && outstanding_) {
    outstanding_ = false;
    --stats_.requests;
    next_poll_ = sent_at_;  // try again on the next call
  }
}

void AtiDriverCore::push(const AtiSample& s) {
  if (count_ == kFifo) {
    head_ = (head_ + 1) % kFifo;
    --count_;
    ++stats_.fifo_overruns;
  }
  fifo_[(head_ + count_) % kFifo] = s;
  ++count_;
}

bool AtiDriverCore::pop(AtiSample& out) {
  if (count_ == 0) return false;
  out = fifo_[head_];
  head_ = (head_ + 1) % kFifo;
  --count_;
  return true;
}

TareResult AtiDriverCore::tare(bool in_contact) {
  TareResult r = TareResult::RefusedNotReady;
  if (state_ == AtiState::Running) r = capture_.start(cfg_.bias, in_contact);
  if (r != TareResult::Started) log_.raise(Fault::TareRefused);
  return r;
}

void AtiDriverCore::set_bias(const GageBias& b) {
  constexpr std::int32_t lim = 32768 * (1 << kBiasFracBits);
  bias_ = b;
  for (auto& v : bias_.q8) v = v > lim ? lim : (v < -lim ? -lim : v);
}

}  // namespace bf::sensing::ati
