// The grinding cell wired together: ATI sensor driver on a CAN port, gravity compensation, the
// RSI link on a datagram port, the pure cell step (cell_loop.hpp) and its supervisor. One object,
// no heap, no virtual calls: the HAL types are template parameters checked by their concepts.
//
// The owner's main loop calls, never blocking:
//   poll()         often (every 50-100 us): sensor frames in/out, newest trusted sample kept, the
//                  RSI gap watch (RsiPacketsMissing while correcting), faults latched by the driver;
//   on_datagram()  whenever a datagram may be waiting: at most one packet per call; for a good
//                  robot packet it compensates the newest sample with the packet's pose (RIst),
//                  runs one cell step and answers with the RKorr increment (and <Stop> in FAULT).
// Sensor polling runs between RSI packets; no step waits on I/O.
//
// One FaultLog is shared by the driver, the link and the cell step, so a latching fault from any
// of them puts the cell into FAULT with that fault's reaction.
//
// The parameter service talks to it through command() and status() (app::CellLink, firmware/app/cell_status.hpp).
// configure() replaces the cell's configuration when it validates and the cell is not correcting;
// the ati and rsi sections are taken at construction only (the driver and link own copies), except
// rsi.session (the session detector's limits), which the link takes at once.
#pragma once

#include <cstdint>

#include "firmware/app/cell_config.hpp"
#include "firmware/app/cell_config_check.hpp"
#include "firmware/app/cell_loop.hpp"
#include "firmware/app/cell_status.hpp"
#include "firmware/rsi/rsi_link.hpp"
#include "firmware/sensing/ati_driver.hpp"
#include "firmware/sensing/frames.hpp"
#include "firmware/sensing/gravity_compensation.hpp"
#include "hal/can.hpp"
#include "hal/clock.hpp"
#include "hal/datagram.hpp"

namespace bf::app {

struct CellCounters {
  std::uint32_t packets = 0;          // robot packets stepped and answered
  std::uint32_t reply_failures = 0;   // reply() did not go out
  std::uint32_t samples = 0;          // trusted sensor samples taken
  std::uint32_t untrusted = 0;        // samples the driver marked untrusted (not used)
  std::uint32_t sessions = 0;         // RSI sessions seen (rsi_session.hpp; the first one included)
  std::uint16_t loop_us = 0, loop_max_us = 0;
};

template <hal::CanPort Can, hal::DatagramPort Link, hal::Clock Clk>
class Cell {
 public:
  // A gap this long means the robot's RSI stopped (its Timeout is 100 late cycles by default): the
  // next packet starts a new session, whose POSCORR total starts at zero (rsi::SessionConfig).
  static constexpr std::uint32_t kNewSessionCycles = rsi::SessionConfig{}.gap_cycles;

  // `cfg` must validate (configure() is the checked path); an invalid one is replaced by the
  // defaults and InvalidParameter is counted.
  Cell(Can& can, Link& link, const Clk& clock, const CellConfig& cfg)
      : clock_(clock),
        cfg_(validate(cfg) == Fault::None ? cfg : default_cell_config()),
        driver_(can, cfg_.ati, loop_.faults),
        link_(link, link_config(cfg_), &loop_.faults) {
    init(cfg_, loop_);
    if (validate(cfg) != Fault::None) loop_.faults.raise(Fault::InvalidParameter);
    model_ = prepare(cfg_);
    gravity_ = sensing::prepare(cfg_.gravity);
  }

  // Starts the sensor's start-up sequence.
  void start() { driver_.start(clock_.now_ns()); }

  void poll() {
    const std::uint64_t now = clock_.now_ns();
    driver_.poll(now);
    sensing::ati::AtiSample s;
    while (driver_.pop(s)) {
      if (s.trusted) {
        sample_ = s;
        have_sample_ = true;
        ++n_.samples;
      } else {
        ++n_.untrusted;
      }
    }
    if (have_packet_ && !gap_reported_) {
      const std::uint64_t cycles = (now - last_packet_ns_) / (std::uint64_t{cfg_.cycle_us} * 1000u);
      if (cycles > cfg_.rsi_missing_limit_cycles && correcting(loop_.sm)) {
        on_rsi_gap(cfg_, loop_, static_cast<std::uint32_t>(cycles));
        gap_reported_ = true;
      }
    }
    react_to_latch(loop_);
  }

  // Handles at most one datagram. True when a robot packet was stepped and answered.
  bool on_datagram() {
    // The link tells a new RSI session (rsi_session.hpp: silence, a new source port, an IPOC that
    // went back or jumped) and has restarted itself, so old RSI's greeting is taken; the robot's
    // POSCORR total restarted at 0 with RSI_ON, so the limiter's copy restarts with it. While
    // correcting this is RsiSessionRestarted (Hold): this packet is answered with <Stop>.
    const rsi::PollResult r = link_.poll(clock_.now_ns());
    if (r.session != rsi::SessionTrigger::None) {
      if (r.session != rsi::SessionTrigger::First) restart_session(loop_);
      ++n_.sessions;
    }
    if (r.event != rsi::LinkEvent::Packet) return false;
    const std::uint64_t now = clock_.now_ns();
    const rsi::RobPacket& pkt = link_.packet();

    if (pkt.has(rsi::kRIst)) {
      pose_ = pkt.rist;
      have_pose_ = true;
    }

    CellInputs in;
    if (have_sample_ && have_pose_) {
      in.force.belt = sensing::compensate(gravity_, sample_.wrench, pose_);
      const std::uint64_t age_ns = now > sample_.t_ns ? now - sample_.t_ns : 0;
      in.force.health.valid = true;
      in.force.health.age_us = age_ns / 1000u > UINT32_MAX ? UINT32_MAX : static_cast<std::uint32_t>(age_ns / 1000u);
      // Critical status and saturation arrive as untrusted samples, which are not kept; the
      // driver raised their faults into the shared log already.
      in.force.health.status = 0;
      in.force.health.saturated = false;
    }
    in.robot_pose = pose_;
    in.robot_delay_present = pkt.has(rsi::kDelay);
    in.robot_delay = pkt.delay;
    in.last_step_us = n_.loop_us;

    const std::uint64_t t0 = clock_.now_ns();
    out_ = step(cfg_, model_, loop_, in);
    const std::uint64_t t1 = clock_.now_ns();
    const std::uint64_t us = (t1 - t0) / 1000u;
    n_.loop_us = us > 0xFFFF ? std::uint16_t{0xFFFF} : static_cast<std::uint16_t>(us);
    if (n_.loop_us > n_.loop_max_us) n_.loop_max_us = n_.loop_us;
    if (out_.tare_requested) do_tare();

    rsi::SenReply rep;
    rep.rkorr = out_.rkorr;
    rep.stop = out_.stop;
    if (link_.reply(rep) != hal::IoResult::Ok) ++n_.reply_failures;
    ++n_.packets;
    last_packet_ns_ = now;
    have_packet_ = true;
    gap_reported_ = false;
    return true;
  }

  // Applies a command now (between cycles); false when the present state refuses it.
  bool command(const Command& cmd) {
    bool tare = false;
    const bool ok = app::command(cfg_, loop_, cmd, &tare);
    if (tare) do_tare();
    return ok;
  }

  // Replaces the configuration (not while correcting). Returns Fault::None or the refusal.
  Fault configure(const CellConfig& cfg) {
    if (correcting(loop_.sm)) {
      loop_.faults.raise(Fault::ParameterLocked);
      return Fault::ParameterLocked;
    }
    const Fault f = validate(cfg);
    if (f != Fault::None) {
      loop_.faults.raise(f);
      return f;
    }
    const sensing::ati::AtiDriverConfig ati = cfg_.ati;
    const rsi::LinkConfig rsi = cfg_.rsi;
    cfg_ = cfg;
    cfg_.ati = ati;
    cfg_.rsi = rsi;
    cfg_.rsi.session = cfg.rsi.session;  // the session rules are the link's live settings
    model_ = prepare(cfg_);
    gravity_ = sensing::prepare(cfg_.gravity);
    link_.set_session_config(link_config(cfg_).session);
    if (loop_.sm.state == CellState::Idle || loop_.sm.state == CellState::Fault) loop_.f_ref_target_n = cfg_.f_ref_n;
    return Fault::None;
  }

  CellStatus status() const {
    CellStatus st;
    st.state = loop_.sm.state;
    st.correcting = correcting(loop_.sm);
    st.latched = loop_.faults.latched();
    st.force_n = out_.f_normal_n;
    st.correction_mm = correction_along_force_axis();
    st.f_ref_now_n = loop_.f_ref_now_n;
    st.loop_us = n_.loop_us;
    st.loop_max_us = n_.loop_max_us;
    st.overruns = loop_.faults.count(Fault::LoopOverrun);
    st.faults = &loop_.faults;
    return st;
  }

  // Total correction sent, as a press depth along the force axis (mm, + = into the belt).
  fx::q16 correction_along_force_axis() const {
    const Pose6& t = loop_.limiter.total;
    const sensing::Vec3 v{t.x, t.y, t.z};
    sensing::Vec3 b = v;
    if (cfg_.correction_frame == CorrectionFrame::Base) b = sensing::rot_apply_transposed(model_.belt_in_base, v);
    else if (cfg_.correction_frame == CorrectionFrame::Tool)
      b = sensing::rot_apply_transposed(model_.belt_in_base, sensing::rot_apply(sensing::rot_from_pose(pose_), v));
    return model_.press_sign * b[static_cast<std::size_t>(model_.axis)];
  }

  const CellOutputs& last_output() const { return out_; }
  const CellLoopState& loop_state() const { return loop_; }
  const CellConfig& config() const { return cfg_; }
  const CellCounters& counters() const { return n_; }
  const FaultLog& faults() const { return loop_.faults; }
  sensing::ati::AtiDriver<Can>& driver() { return driver_; }
  rsi::RsiLink<Link>& link() { return link_; }
  bool has_sample() const { return have_sample_; }
  const sensing::ati::AtiSample& newest_sample() const { return sample_; }

 private:
  // The session rules count in the cell's cycle.
  static rsi::LinkConfig link_config(const CellConfig& c) {
    rsi::LinkConfig l = c.rsi;
    l.session.cycle_us = c.cycle_us;
    return l;
  }

  void do_tare() {
    const bool in_contact = have_sample_ && cfg_.contact_threshold_n < fx::abs(out_.f_normal_n);
    if (driver_.tare(in_contact) != sensing::TareResult::Started) loop_.faults.raise(Fault::TareRefused);
  }

  const Clk& clock_;
  CellConfig cfg_;
  CellLoopState loop_{};
  CellModel model_{};
  sensing::GravityModel gravity_{};
  sensing::ati::AtiDriver<Can> driver_;
  rsi::RsiLink<Link> link_;
  CellOutputs out_{};
  sensing::ati::AtiSample sample_{};
  bool have_sample_ = false;
  Pose6 pose_{};
  bool have_pose_ = false;
  bool have_packet_ = false;
  bool gap_reported_ = false;
  std::uint64_t last_packet_ns_ = 0;
  CellCounters n_{};
};

}  // namespace bf::app
