// The grinding cell as one object, the same on every board (beltforced, the NUCLEO-H743ZI image,
// the QEMU board, the lockstep simulation): the ATI driver and the CANopen node on one CAN port,
// gravity compensation, the RSI link and its session detector on a datagram port, the pure cell
// step (firmware/app/cell_loop.hpp) and its supervisor, the CAN fault watch, the watchdog kick and
// the live-configuration rules (live_config.hpp). No heap, no exceptions, no virtual calls; the
// HAL types are template parameters checked by their concepts. docs/cell-loop.md has the rules.
//
// Event API (every call bounded, never blocking; `now` from the board's clock):
//   boot()          once: the node loads the stored record (StoreCorrupt + defaults when it is
//                   unreadable), the set is applied, a watchdog reset is reported (WatchdogReset),
//                   the sensor's start-up begins. The board starts its watchdog itself, before
//                   any wait that could hang.
//   poll_rsi()      at most kMaxDatagrams datagrams; for each robot packet: the CAN frames that
//                   came with it (at most kCanBeforeStep = 32: a sample at most a few ms old on a
//                   loaded bus; the sensor's taken, the node's held), gravity compensation with the
//                   packet's pose, one cell step, the reply, then the held frames to the node. The
//                   robot's reply is served before any other CAN traffic: a flood of SDO requests
//                   delays it by reading at most kCanBeforeStep frames, never by answering them.
//   poll_can()      at most kMaxCanFrames frames: the node's (LSS, NMT, SDO, SYNC, PDO) first, the rest to the
//                   sensor driver; the driver's next request; the CAN fault watch.
//   tick()          timers: the node's heartbeat/TPDO/EMCY/deferred resets, the
//                   RSI gap watch, the watchdog kick.
//   poll()          poll_rsi(), poll_can(), tick(): a main loop that calls this often needs nothing else.
// poll_can(now) and tick(now) take a time the board read already (one clock read per loop pass).
// A call that stops at its bound leaves the rest queued for the next call and counts it
// (RuntimeCounters::can_deferred / rsi_deferred).
//
// The one rule per behaviour (docs/cell-loop.md, "One runtime"):
//   tare            refused (TareRefused) when the newest compensated force is above the contact
//                   threshold or no sample came yet: never capture a bias under load;
//   untrusted       a sample the driver marks untrusted (critical status, gage saturation, stuck)
//                   never reaches the controller; the driver latched its fault (reaction: retract);
//                   the force used stays the newest trusted one, aging toward SensorTimeout;
//   sensor status   the supervisor sees the status word of the sample in use (warnings only: a
//                   critical one is never trusted) and its saturation flag;
//   robot commands  <BfCmd> in a robot packet (rsi/robot_command.hpp) is applied before that
//                   packet's step, through command() as a CAN command is, and its F_ref through the
//                   node's write of 0x2200 cell.f_ref_n (range, cross-check, live rule, ramp) as an
//                   SDO write is; only when rsi.commands_enabled, else refused and counted (210);
//   CAN faults      from the port's status: entering bus-off latches CanBusOff (retract); entering
//                   error-passive counts CanErrorPassive; a rising RX-overflow count counts
//                   CanRxOverflow.
// Parameters: every change of the node's set (SDO write, restore + reset, record load, NMT reset
// node) goes through apply(), the one path, which also takes the board's overrides (a command line
// beltforced was started with) so that an override is validated and applied the same way.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "firmware/app/cell_config.hpp"
#include "firmware/app/cell_loop.hpp"
#include "firmware/params/cell_link.hpp"
#include "firmware/params/param_node.hpp"
#include "firmware/params/param_rules.hpp"
#include "firmware/params/param_set.hpp"
#include "firmware/rsi/rsi_link.hpp"
#include "firmware/runtime/live_config.hpp"
#include "firmware/runtime/robot_command_edge.hpp"
#include "firmware/sensing/ati_driver.hpp"
#include "firmware/sensing/frames.hpp"
#include "firmware/sensing/gravity_compensation.hpp"
#include "hal/can.hpp"
#include "hal/clock.hpp"
#include "hal/datagram.hpp"
#include "hal/param_store.hpp"
#include "hal/watchdog.hpp"

namespace bf::runtime {

struct RuntimeCounters {
  std::uint32_t packets = 0;          // robot packets stepped and answered
  std::uint32_t reply_failures = 0;   // reply() did not go out
  std::uint32_t samples = 0;          // trusted sensor samples taken
  std::uint32_t untrusted = 0;        // samples the driver marked untrusted (not used)
  std::uint32_t sessions = 0;         // RSI sessions seen (the first one included)
  std::uint32_t can_frames = 0;       // frames received
  std::uint32_t can_deferred = 0;     // calls that stopped at their frame bound (rest left queued)
  std::uint32_t rsi_deferred = 0;     // poll_rsi() calls that stopped at their datagram bound
  std::uint32_t sets_applied = 0;     // parameter sets taken (boot included)
  std::uint32_t sets_refused = 0;     // sets refused by apply() (an override made them invalid)
  std::uint32_t filter_failures = 0;  // the CAN port refused its acceptance filters (retried each tick)
  // The robot program's commands (<BfCmd>, serve_robot_command): carried out, refused (the gate
  // rsi.commands_enabled was off, the state machine or the F_ref write refused; fault 210), bad
  // values (fault 209; once per run of bad packets).
  std::uint32_t robot_commands = 0, robot_commands_refused = 0, robot_commands_malformed = 0;
  std::uint16_t step_us = 0, step_max_us = 0;  // packet in -> reply out
};

// What a board may impose on every parameter set before it is validated (beltforced's command
// line): a plain function and its context, no allocation, no virtual call.
struct Overrides {
  void (*fn)(void* ctx, params::ParamSet& p) = nullptr;
  void* ctx = nullptr;
};

struct RuntimeOptions {
  Overrides overrides{};
  bool approach_on_session_start = false;  // commissioning aid: Enable + Approach at each RSI session start
};

// Result of one poll_rsi() call, for the board's statistics.
struct RsiPoll {
  std::uint32_t packets = 0;   // robot packets answered in this call
  std::uint64_t last_reply_ns = 0;
  bool new_session = false;    // a session other than the first opened in this call
};

template <hal::CanPort Can, hal::DatagramPort Link, hal::Clock Clk, hal::ParamStore Store, hal::Watchdog Wd>
class CellRuntime {
 public:
  static constexpr int kMaxCanFrames = 32;   // per poll_can()
  static constexpr int kCanBeforeStep = 32;  // per robot packet, before its step (the freshest sample)
  static constexpr int kMaxDatagrams = 4;    // per poll_rsi()

  // The parameter node's view of the cell (params::CellLink).
  struct Glue {
    CellRuntime* rt;
    bool command(const app::Command& cmd) { return rt->command(cmd); }
    params::CellStatus status() const { return rt->status(); }
  };
  using Node = params::ParamNode<Can, Store, Glue>;

  CellRuntime(Can& can, Link& link, const Clk& clock, Store& store, Wd& wd, const RuntimeOptions& opt = {})
      : can_(can), port_(link), clock_(clock), wd_(wd), opt_(opt), node_(can, store, glue_) {}
  CellRuntime(const CellRuntime&) = delete;
  CellRuntime& operator=(const CellRuntime&) = delete;

  // Loads the stored set (or defaults), applies it, reports a watchdog reset, starts the sensor.
  // False when no valid set could be applied (the overrides made every set invalid).
  bool boot() {
    const std::uint64_t now = clock_.now_ns();
    node_.boot(now);
    const bool ok = apply(node_.params(), true);
    applied_generation_ = node_.generation();
    if (node_.store_corrupt()) loop_.faults.raise(Fault::StoreCorrupt);
    if (wd_.caused_last_reset()) loop_.faults.raise(Fault::WatchdogReset);
    set_filters();
    driver_->start(now);
    return ok;
  }

  // The clock is read once on entry and once per reply (a clock read is not free everywhere:
  // emulated machines trap it).
  RsiPoll poll_rsi() {
    RsiPoll r;
    std::uint64_t now = clock_.now_ns();
    for (int k = 0; k < kMaxDatagrams; ++k) {
      const rsi::PollResult p = link_->poll(now);
      if (p.event == rsi::LinkEvent::Idle) return r;
      if (p.session != rsi::SessionTrigger::None) on_new_session(p.session, r);
      if (p.event != rsi::LinkEvent::Packet) continue;  // a greeting, or counted by the link under its fault
      now = serve_packet(now);
      ++r.packets;
      r.last_reply_ns = now;
      if (stop_sent_) return r;
    }
    ++n_.rsi_deferred;
    return r;
  }

  void poll_can() { poll_can(clock_.now_ns()); }
  void poll_can(std::uint64_t now) {
    drain_can(kMaxCanFrames, now);
    hal::CanFrame tx;
    if (driver_->next_tx(now, tx) && can_.send(tx) != hal::IoResult::Ok) driver_->tx_refused();
    watch_can();
  }

  // (The sensor driver's next request goes out in poll_can(), which every main loop calls too.)
  void tick() { tick(clock_.now_ns()); }
  void tick(std::uint64_t now) {
    take_samples();
    node_.tick(now);
    apply_if_changed();
    // The PLC's heartbeat (0x1016) stopped: while the cell corrects that is a fault with a
    // retract, as a lost robot is; idle, the node has counted it (heartbeat_losses()).
    if (node_.take_heartbeat_lost() && status().correcting) raise_fault(Fault::PlcHeartbeatLost);
    // RPDO1 errors into the cell's fault log (counted: EMCY at the first, 0x1003, telemetry).
    for (; rpdo_short_seen_ != node_.rpdo_length_errors(); ++rpdo_short_seen_) raise_fault(Fault::RpdoLength);
    for (; rpdo_refused_seen_ != node_.rpdo_refusals(); ++rpdo_refused_seen_) raise_fault(Fault::RpdoRefused);
    // A fault latched since the step (the driver, the CAN watch) takes its reaction before the RSI
    // gap watch can dispatch one of its own: the first latching fault decides (a bus-off in the
    // pass that also reported the gap ended in a hold instead of 503's retract: found by the soak).
    (void)app::react_to_latch(loop_);
    watch_rsi_gap(now);
    (void)app::react_to_latch(loop_);
    // The watchdog proves the loop runs; a latched fault does not stop the kicks (the cell's own
    // reaction handles it), a stuck loop does.
    wd_.kick();
  }

  void poll() {
    (void)poll_rsi();
    const std::uint64_t now = clock_.now_ns();
    poll_can(now);
    tick(now);
  }

  // Applies a command now (between cycles); false when the present state refuses it.
  bool command(const app::Command& cmd) {
    bool tare = false;
    const bool ok = app::command(cfg(), loop_, cmd, &tare);
    if (ok && tare) do_tare();
    return ok;
  }

  // Safe stop: the next robot packet is answered with a zero correction (and <Stop>1</Stop> when
  // stop_robot); stop_sent() tells when that reply went out.
  void request_safe_stop(bool stop_robot) {
    stopping_ = true;
    stop_robot_ = stop_robot;
  }
  bool stop_sent() const { return stop_sent_; }

  // A board-level fault (e.g. the CAN controller never joined the bus) into the cell's log: its
  // reaction, history entry and EMCY follow as for any other.
  void raise_fault(Fault f) { loop_.faults.raise(f); }

  params::CellStatus status() const {
    params::CellStatus st;
    st.state = loop_.sm.state;
    st.correcting = app::correcting(loop_.sm);
    st.latched = loop_.faults.latched();
    st.force_n = out_.f_normal_n;
    st.correction_mm = correction_along_force_axis();
    st.f_ref_now_n = loop_.f_ref_now_n;
    st.loop_us = n_.step_us;
    st.loop_max_us = n_.step_max_us;
    st.overruns = loop_.faults.count(Fault::LoopOverrun);
    st.robot_commands = n_.robot_commands;
    st.robot_commands_refused = n_.robot_commands_refused + n_.robot_commands_malformed;
    st.passes_learnt = loop_.learn.passes;
    st.faults = &loop_.faults;
    return st;
  }

  // Total correction sent, as a press depth along the force axis (mm, + = into the belt).
  q16 correction_along_force_axis() const {
    const Pose6& t = loop_.limiter.total;
    const sensing::Vec3 v{t.x, t.y, t.z};
    sensing::Vec3 b = v;
    const app::CellConfig& c = cfg();
    if (c.correction_frame == app::CorrectionFrame::Base) b = sensing::rot_apply_transposed(model_.belt_in_base, v);
    else if (c.correction_frame == app::CorrectionFrame::Tool)
      b = sensing::rot_apply_transposed(model_.belt_in_base, sensing::rot_apply(sensing::rot_from_pose(pose_), v));
    return model_.press_sign * b[static_cast<std::size_t>(model_.axis)];
  }

  const app::CellConfig& config() const { return set_.cell; }
  const params::ParamSet& params() const { return set_; }
  const app::CellOutputs& last_output() const { return out_; }
  const app::CellLoopState& loop_state() const { return loop_; }
  const FaultLog& faults() const { return loop_.faults; }
  const RuntimeCounters& counters() const { return n_; }
  const sensing::ati::AtiDriverCore& driver() const { return *driver_; }
  const rsi::RsiLink<Link>& link() const { return *link_; }
  const Node& node() const { return node_; }
  Node& node() { return node_; }  // for the board: ParamNode::set_program(), bootloader_requested()
  const hal::CanStatus& can_status() const { return last_can_; }
  bool has_sample() const { return have_sample_; }
  const sensing::ati::AtiSample& newest_sample() const { return sample_; }

 private:
  const app::CellConfig& cfg() const { return set_.cell; }

  // The one path for a new parameter set (live_config.hpp). `first`: at boot (nothing runs yet).
  bool apply(const params::ParamSet& from_node, bool first) {
    params::ParamSet cand = from_node;
    if (opt_.overrides.fn != nullptr) opt_.overrides.fn(opt_.overrides.ctx, cand);
    if (params::validate(cand) != Fault::None) {
      loop_.faults.raise(Fault::InvalidParameter);
      ++n_.sets_refused;
      if (!first) return false;
      cand = params::default_param_set();  // nothing valid to keep: the defaults (with the board's overrides if they pass)
      if (opt_.overrides.fn != nullptr) opt_.overrides.fn(opt_.overrides.ctx, cand);
      if (params::validate(cand) != Fault::None) cand = params::default_param_set();
    }
    ++n_.sets_applied;
    if (first) {
      set_ = cand;
      app::init(cfg(), loop_);
      driver_.emplace(driver_config(), loop_.faults);
      link_.emplace(port_, link_config(), &loop_.faults);
    } else if (app::correcting(loop_.sm)) {
      const app::CellConfig before = cfg();
      take_live(set_.cell, cand.cell);  // the node refused every other row while correcting
      set_.canopen = cand.canopen;      // the node's own timers (live rows 0x1017, 0x1800/1801:05)
      bumpless_gains(before, cfg(), out_.pid, loop_);
      if (before.f_ref_n != cfg().f_ref_n) {
        loop_.f_ref_target_n = cfg().f_ref_n;
        control::forget(loop_.learn);  // another reference: another program (in FORCE the ramp says so too)
      }
    } else {
      const sensing::ati::AtiDriverConfig ati_before = driver_config();
      const rsi::LinkConfig link_before = link_config();
      const bool f_ref_changed = set_.cell.f_ref_n != cand.cell.f_ref_n;
      // Another reference or another learning setup is another program: what was learnt goes.
      if (f_ref_changed || !(set_.cell.pass_learning == cand.cell.pass_learning)) control::forget(loop_.learn);
      set_ = cand;
      if (f_ref_changed || loop_.sm.state == app::CellState::Idle || loop_.sm.state == app::CellState::Fault)
        loop_.f_ref_target_n = cfg().f_ref_n;
      // The sensor and RSI transport settings need their owner restarted: done here, while the
      // cell is not correcting (the sensor's start-up takes ~0.3 s before the next approach).
      if (!same(ati_before, driver_config())) {
        driver_.emplace(driver_config(), loop_.faults);
        have_sample_ = false;
        set_filters();
        driver_->start(clock_.now_ns());
      } else {
        driver_->set_lost_timeout_ns(driver_config().lost_timeout_ns);  // the cell's limit: no restart
      }
      const rsi::LinkConfig lc = link_config();
      if (!(lc.robot == link_before.robot) || lc.send_ak != link_before.send_ak || !same_type(lc, link_before))
        link_.emplace(port_, lc, &loop_.faults);
      else
        link_->set_session_config(lc.session);
    }
    model_ = app::prepare(cfg());
    gravity_ = sensing::prepare(cfg().gravity);
    return true;
  }

  void apply_if_changed() {
    // The node ID changes at an NMT reset communication too, without a new parameter generation:
    // the filters follow whichever ID the node answers on.
    if (filters_pending_ || !same_filters(node_.filters(), node_filters_)) set_filters();
    if (node_.generation() == applied_generation_) return;
    applied_generation_ = node_.generation();
    const std::uint8_t base_before = cfg().ati.base_id;
    (void)apply(node_.params(), false);
    if (!same_filters(node_.filters(), node_filters_) || cfg().ati.base_id != base_before) set_filters();
  }

  // The driver declares the sensor lost by the cell's own limit (limits.sensor_timeout_us) as well
  // as by its request count, so IDLE and the active states share one timeout. That limit is taken
  // by the running driver (same() leaves it out): writing it never restarts the sensor.
  sensing::ati::AtiDriverConfig driver_config() const {
    sensing::ati::AtiDriverConfig a = cfg().ati;
    a.lost_timeout_ns = std::uint64_t{cfg().sensor_timeout_us} * 1000u;
    return a;
  }
  // The session rules count in the cell's cycle.
  rsi::LinkConfig link_config() const {
    rsi::LinkConfig l = cfg().rsi;
    l.session.cycle_us = cfg().cycle_us;
    return l;
  }
  static bool same(const sensing::ati::AtiDriverConfig& a, const sensing::ati::AtiDriverConfig& b) {
    return a.base_id == b.base_id && a.baud_code == b.baud_code && a.calibration_slot == b.calibration_slot &&
           a.poll_period_ns == b.poll_period_ns && a.response_timeout_ns == b.response_timeout_ns &&
           a.startup_attempts == b.startup_attempts && a.lost_after == b.lost_after && a.stuck_samples == b.stuck_samples &&
           a.restart_interval_ns == b.restart_interval_ns && a.bias.samples == b.bias.samples &&
           a.units_before_3_7.force == b.units_before_3_7.force && a.units_before_3_7.torque == b.units_before_3_7.torque;
  }
  static bool same_type(const rsi::LinkConfig& a, const rsi::LinkConfig& b) { return a.sen_type.view() == b.sen_type.view(); }

  static bool same_filters(const std::array<hal::CanFilter, Node::kFilters>& a, const std::array<hal::CanFilter, Node::kFilters>& b) {
    for (std::size_t k = 0; k < a.size(); ++k)
      if (a[k].id != b[k].id || a[k].mask != b[k].mask) return false;
    return true;
  }

  // The sensor's filter first: a port with a receive queue for it alone (hal/linux's
  // PriorityCanPort) gives the first filter of the set that queue, so traffic to the node cannot
  // push the sensor's answers out.
  void set_filters() {
    node_filters_ = node_.filters();
    std::array<hal::CanFilter, Node::kFilters + 1> filters{sensing::ati::base_filter(cfg().ati.base_id)};
    for (std::size_t k = 0; k < Node::kFilters; ++k) filters[k + 1] = node_filters_[k];
    // A port that refused its filters keeps its old ones (the node would not hear its new ID):
    // counted, and tried again at every tick until the port takes them.
    filters_pending_ = can_.set_filters(std::span<const hal::CanFilter>(filters)) != hal::IoResult::Ok;
    if (filters_pending_) ++n_.filter_failures;
  }

  // The bus is shared: the node takes what is addressed to it, the driver the rest.
  void drain_can(int bound, std::uint64_t now) {
    hal::CanFrame f;
    int k = 0;
    for (; k < bound && can_.receive(f) == hal::IoResult::Ok; ++k) {
      ++n_.can_frames;
      if (!node_.handle_frame(f, now)) driver_->on_frame(f, now);
      apply_if_changed();
    }
    if (k == bound) ++n_.can_deferred;
    take_samples();
  }

  // Before a robot packet's step: the sensor's frames now, the rest (NMT, SDO, PDO: the PLC's
  // traffic to the node) held until the reply is out, so that a flood of requests to this node
  // delays the robot by reading frames, never by answering them (issue 16: 6,000 SDO requests a
  // second made replies late). At most kCanBeforeStep frames; the held ones keep their order.
  void drain_before_step(std::uint64_t now) {
    const std::uint32_t lo = std::uint32_t{cfg().ati.base_id} << 4;
    hal::CanFrame f;
    int k = 0;
    for (; k < kCanBeforeStep && held_n_ < held_.size() && can_.receive(f) == hal::IoResult::Ok; ++k) {
      ++n_.can_frames;
      if (!f.extended && f.id >= lo && f.id <= (lo | 0x0Fu)) driver_->on_frame(f, now);
      else held_[held_n_++] = f;
    }
    if (k == kCanBeforeStep) ++n_.can_deferred;
    take_samples();
  }
  void release_held(std::uint64_t now) {
    for (std::size_t i = 0; i < held_n_; ++i) {
      if (!node_.handle_frame(held_[i], now)) driver_->on_frame(held_[i], now);
      apply_if_changed();
    }
    held_n_ = 0;
  }

  void take_samples() {
    sensing::ati::AtiSample s;
    while (driver_->pop(s)) {
      if (s.trusted) {
        sample_ = s;
        have_sample_ = true;
        ++n_.samples;
      } else {
        ++n_.untrusted;  // its fault is in the shared log already (the driver raised it)
      }
    }
  }

  void watch_can() {
    const hal::CanStatus cs = can_.status();
    if (cs.state == hal::CanBusState::BusOff && last_can_.state != hal::CanBusState::BusOff) {
      loop_.faults.raise(Fault::CanBusOff);
      node_.on_communication_error();  // 0x1029
    }
    if (cs.state == hal::CanBusState::ErrorPassive && last_can_.state != hal::CanBusState::ErrorPassive)
      loop_.faults.raise(Fault::CanErrorPassive);
    if (cs.rx_overflows != last_can_.rx_overflows) loop_.faults.raise(Fault::CanRxOverflow);
    last_can_ = cs;
  }

  // RsiPacketsMissing (Hold) once a gap while correcting exceeds rsi_missing_limit_cycles, also
  // when it is past the session gap by then (the next packet opens a new session, which while
  // correcting is RsiSessionRestarted, rsi_session.hpp): a robot gone silent while the cell
  // corrects is a fault either way. (This used to return first on a silence past the session gap;
  // with gap_cycles equal to the limit, which validate() accepts, the fault then never came and
  // the cell stayed in FORCE without a robot: found on the emulated MCU, run-cell-node.sh faults.)
  // A motion needs the robot: no packet for rsi_missing_limit_cycles while correcting is
  // RsiPacketsMissing (206, Hold). A motion commanded with no robot packet since it began (an
  // approach before RSI_ON, a retract after the robot left) gets the session gap instead
  // (rsi.session_gap_cycles: the robot may be just starting), then the same fault: the cell never
  // stays in APPROACH or RETRACT for good, and an NMT reset waiting for the motion gets its turn.
  void watch_rsi_gap(std::uint64_t now) {
    const bool moving = app::correcting(loop_.sm);
    if (moving && !was_correcting_) {
      motion_start_ns_ = now;
      gap_reported_ = false;
    }
    was_correcting_ = moving;
    if (!moving || gap_reported_) return;
    const bool packet_since_start = have_packet_ && last_packet_ns_ >= motion_start_ns_;
    const std::uint64_t since = packet_since_start ? last_packet_ns_ : motion_start_ns_;
    if (now <= since) return;
    const std::uint64_t cycles = (now - since) / (std::uint64_t{cfg().cycle_us} * 1000u);
    const std::uint64_t limit = packet_since_start ? cfg().rsi_missing_limit_cycles
                                                   : std::max<std::uint64_t>(cfg().rsi_missing_limit_cycles, cfg().rsi.session.gap_cycles);
    if (cycles > limit) {
      // on_rsi_gap raises its fault in loop_ and dispatches the reaction; the Fault it returns is
      // for callers without a fault log.
      (void)app::on_rsi_gap(cfg(), loop_, static_cast<std::uint32_t>(cycles > 0xFFFFFFFFu ? 0xFFFFFFFFu : cycles));
      gap_reported_ = true;
    }
  }

  // The robot's POSCORR total restarted at 0 with RSI_ON: the limiter's copy restarts with it. While
  // correcting this is RsiSessionRestarted (Hold): this packet is answered with <Stop>.
  void on_new_session(rsi::SessionTrigger why, RsiPoll& r) {
    if (why != rsi::SessionTrigger::First) {
      (void)app::restart_session(loop_);
      r.new_session = true;
    }
    ++n_.sessions;
    robot_cmd_.restart();
    if (opt_.approach_on_session_start && !stopping_) {
      (void)command(app::Command{app::CommandKind::Enable, q16::one()});
      (void)command(app::Command{app::CommandKind::Approach, q16{}});
    }
  }

  // Returns the time the reply went out.
  std::uint64_t serve_packet(std::uint64_t t_in) {
    drain_before_step(t_in);  // the sensor frames that came with the packet, bounded
    const rsi::RobPacket& pkt = link_->packet();
    if (pkt.has(rsi::kRIst)) {
      pose_ = pkt.rist;
      have_pose_ = true;
    }
    app::CellInputs in;
    if (have_sample_ && have_pose_) {
      in.force.belt = sensing::compensate(gravity_, sample_.wrench, pose_);
      const std::uint64_t age_ns = t_in > sample_.t_ns ? t_in - sample_.t_ns : 0;
      in.force.health.valid = true;
      in.force.health.age_us = age_ns / 1000u > UINT32_MAX ? UINT32_MAX : static_cast<std::uint32_t>(age_ns / 1000u);
      in.force.health.status = sample_.status;
      in.force.health.saturated = false;  // a saturated sample is never trusted (driver)
    }
    serve_robot_command(pkt);
    in.robot_pose = pose_;
    in.robot_delay_present = pkt.has(rsi::kDelay);
    in.robot_delay = pkt.delay;
    in.last_step_us = n_.step_us;
    out_ = app::step(cfg(), model_, loop_, in);
    if (out_.tare_requested) do_tare();

    rsi::SenReply rep;
    rep.rkorr = out_.rkorr;
    rep.stop = out_.stop;
    if (stopping_) {
      rep.rkorr = Pose6{};
      rep.stop = stop_robot_;
      stop_sent_ = true;
    }
    if (link_->reply(rep) != hal::IoResult::Ok) ++n_.reply_failures;
    const std::uint64_t t_out = clock_.now_ns();
    const std::uint64_t us = (t_out - t_in) / 1000u;
    n_.step_us = us > 0xFFFF ? std::uint16_t{0xFFFF} : static_cast<std::uint16_t>(us);
    if (n_.step_us > n_.step_max_us) n_.step_max_us = n_.step_us;
    ++n_.packets;
    last_packet_ns_ = t_in;
    have_packet_ = true;
    gap_reported_ = false;
    release_held(t_out);
    return t_out;
  }

  // The robot program's command in this packet (robot_command_edge.hpp decides whether there is
  // one), by the same rules as the PLC's: the reference first (a command that brings its own F_ref
  // must not approach with the old one), then the state change through command().
  void serve_robot_command(const rsi::RobPacket& pkt) {
    const CommandEdge edge = robot_cmd_.on_packet(pkt);
    if (edge == CommandEdge::None) return;
    if (edge == CommandEdge::Malformed) {
      ++n_.robot_commands_malformed;
      loop_.faults.raise(Fault::RsiBadCommand);
      return;
    }
    if (!cfg().robot_commands_enabled || !robot_command(pkt.bf)) {
      ++n_.robot_commands_refused;
      loop_.faults.raise(Fault::RsiCommandRefused);
      return;
    }
    ++n_.robot_commands;
  }
  // Fref 0 is "not set" ($SEN_PREA[1] reads 0 until the program writes it): the reference stays.
  bool robot_command(const rsi::RobotCommand& c) {
    if (c.has_fref && c.fref_n != q16::zero()) {
      const params::WriteResult w = node_.write_local(0x2200, 0, c.fref_n.raw());
      if (w.abort != canopen::Abort::None) {
        loop_.faults.raise(w.fault);  // 303 outside the working range, 401 outside the row: counted
        return false;
      }
      apply_if_changed();  // the live rule and the ramp, from this packet's step on
    }
    switch (c.code) {
      case rsi::RobotCommandCode::None: return true;
      case rsi::RobotCommandCode::Approach:
        // No PLC may be on the bus to enable the cell: the program's approach enables it, as
        // --approach-on-start does; the PLC's say over the robot's commands is the gate.
        (void)command(app::Command{app::CommandKind::Enable, q16::one()});
        return command(app::Command{app::CommandKind::Approach, q16{}});
      case rsi::RobotCommandCode::Retract: return command(app::Command{app::CommandKind::Retract, q16{}});
      case rsi::RobotCommandCode::Reset: return command(app::Command{app::CommandKind::Reset, q16{}});
      case rsi::RobotCommandCode::Tare: return command(app::Command{app::CommandKind::Tare, q16{}});
    }
    return false;
  }

  // Never capture a bias under load: the newest compensated force must be below the contact
  // threshold. Before the robot's first pose nothing has moved the tool (no correction was ever
  // sent), and compensation without its pose would be meaningless: not in contact.
  void do_tare() {
    bool in_contact = false;
    if (!have_sample_) {
      in_contact = true;  // nothing to judge by: the driver refuses (not ready) anyway
    } else if (have_pose_) {
      const Wrench6 belt = sensing::compensate(gravity_, sample_.wrench, pose_);
      const q16 f_n = -(model_.press_sign * belt[static_cast<std::size_t>(model_.axis)]);
      in_contact = cfg().contact_threshold_n < fx::abs(f_n);
    }
    if (driver_->tare(in_contact) != sensing::TareResult::Started) loop_.faults.raise(Fault::TareRefused);
  }

  Can& can_;
  Link& port_;
  const Clk& clock_;
  Wd& wd_;
  RuntimeOptions opt_;
  params::ParamSet set_ = params::default_param_set();
  app::CellLoopState loop_{};
  app::CellModel model_{};
  sensing::GravityModel gravity_{};
  bool filters_pending_ = false;  // the port refused the last set_filters()
  std::optional<sensing::ati::AtiDriverCore> driver_;
  std::optional<rsi::RsiLink<Link>> link_;
  Glue glue_{this};
  Node node_;
  std::uint32_t applied_generation_ = 0;
  std::array<hal::CanFrame, kCanBeforeStep> held_{};  // frames for the node read before a step
  std::size_t held_n_ = 0;
  std::array<hal::CanFilter, Node::kFilters> node_filters_{};  // the node's filters last given to the port
  std::uint32_t rpdo_short_seen_ = 0, rpdo_refused_seen_ = 0;   // the node's RPDO counts raised as faults
  app::CellOutputs out_{};
  sensing::ati::AtiSample sample_{};
  bool have_sample_ = false;
  Pose6 pose_{};
  bool have_pose_ = false;
  bool have_packet_ = false;
  bool gap_reported_ = false;
  bool was_correcting_ = false;
  std::uint64_t motion_start_ns_ = 0;
  std::uint64_t last_packet_ns_ = 0;
  hal::CanStatus last_can_{};
  bool stopping_ = false, stop_robot_ = true, stop_sent_ = false;
  RobotCommandEdge robot_cmd_{};
  RuntimeCounters n_{};
};

}  // namespace bf::runtime
