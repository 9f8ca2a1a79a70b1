#include "boards/linux-rt/daemon.hpp"

#include <signal.h>
#include <sys/epoll.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "firmware/app/cell_config_check.hpp"
#include "firmware/params/param_record.hpp"

namespace bf::linuxrt {

namespace {
// How long a safe stop waits for the robot's next packet. Waiting moves nothing (no packet, no
// correction), so it can be generous: a jittery network or a 12 ms cycle must not lose the
// final zero reply. Well inside the unit's TimeoutStopSec.
constexpr std::uint64_t kStopGraceNs = 250'000'000;
// At most this many datagrams per wake-up (a robot sends one per cycle).
constexpr int kMaxDatagramsPerWake = 8;

const char* fault_name(Fault f) {
  const FaultInfo* i = fault_info(f);
  return i ? i->name.data() : "none";
}

bool saturated(const sensing::ati::AtiSample& s) {
  for (auto g : s.gages)
    if (g == sensing::ati::kGageMax || g == sensing::ati::kGageMin) return true;
  return false;
}
}  // namespace

Daemon::Daemon(const Options& o)
    : opt_(o),
      store_(o.param_file),
      watchdog_(o.watchdog_device, o.param_file + ".watchdog"),
      stats_(4000, 2000) {}

Daemon::~Daemon() {
  for (int fd : {epoll_fd_, signal_fd_})
    if (fd >= 0) ::close(fd);
}

// Takes a parameter set (from the node: boot, SDO writes, restore). The first one sets the cell
// up; later ones are re-validated and swapped in without resetting the cell's state (the node
// already refused not-live changes while the cell is correcting). An invalid set is refused.
bool Daemon::apply_parameters(const params::ParamSet& p, bool first) {
  params::ParamSet cand = p;
  app::CellConfig& c = cand.cell;
  if (opt_.cycle_us != 0) c.cycle_us = c.pid.tc_us = c.speed_gain.tc_us = opt_.cycle_us;
  if (const Fault f = app::validate(c); f != Fault::None) {
    std::fprintf(stderr, "beltforced: %s cell configuration invalid (fault %u %s)\n", first ? "the" : "refused a new",
                 static_cast<unsigned>(f), fault_name(f));
    if (!first) cell_.faults.raise(Fault::InvalidParameter);
    return false;
  }
  params_ = cand;
  model_ = app::prepare(params_.cell);
  gravity_ = sensing::prepare(params_.cell.gravity);
  if (first) app::init(params_.cell, cell_);
  if (link_) link_->set_session_config(session_config());
  stats_ = first ? LoopStats(params_.cell.cycle_us, params_.cell.step_budget_us) : stats_;
  return true;
}

bool Daemon::start() {
  if (!can_.open(opt_.can_interface)) {
    std::fprintf(stderr, "beltforced: CAN: %s (bring it up: docs/linux-rt.md)\n", can_.error().c_str());
    return false;
  }
  {
    const hal::CanLinkInfo& l = can_.link();
    if (!l.up) std::fprintf(stderr, "beltforced: warning: %s is down: nothing can be sent (ip link set %s up)\n",
                            opt_.can_interface.c_str(), opt_.can_interface.c_str());
    const std::uint32_t want = sensing::ati::bit_rate_of(ati_cfg_.baud_code);
    if (l.bitrate != 0 && l.bitrate != want)
      std::fprintf(stderr, "beltforced: warning: %s runs at %u bit/s, the sensor is configured for %u bit/s\n",
                   opt_.can_interface.c_str(), l.bitrate, want);
    if (l.has_controller && l.state != hal::CanBusState::ErrorActive)
      std::fprintf(stderr, "beltforced: warning: %s controller state %u at start (TEC %u REC %u)\n",
                   opt_.can_interface.c_str(), static_cast<unsigned>(l.state), l.tec, l.rec);
  }
  if (!udp_.open(opt_.rsi_bind)) {
    std::fprintf(stderr, "beltforced: RSI: %s\n", udp_.error().c_str());
    return false;
  }
  ati_cfg_.base_id = opt_.sensor_base_id;
  ati_cfg_.calibration_slot = opt_.calibration_slot;
  ati_cfg_.response_timeout_ns = opt_.sensor_timeout_us * 1000u;
  if (!sensing::ati::validate(ati_cfg_)) {
    std::fprintf(stderr, "beltforced: ATI driver configuration invalid\n");
    return false;
  }
  ati_.emplace(ati_cfg_, cell_.faults);
  node_.emplace(can_, store_, glue_);
  node_->boot(clock_.now_ns());
  const params::LoadResult& lr = node_->last_load();
  if (lr.status == params::RecordStatus::Empty) {
    std::printf("beltforced: no parameter record at %s: defaults in use\n", store_.path().c_str());
  } else if (node_->store_corrupt()) {
    cell_.faults.raise(Fault::StoreCorrupt);
    std::fprintf(stderr, "beltforced: warning: parameter record %s unusable (record status %u%s%s): defaults in use (fault %u)\n",
                 store_.path().c_str(), static_cast<unsigned>(lr.status), store_.error().empty() ? "" : ", ",
                 store_.error().c_str(), static_cast<unsigned>(Fault::StoreCorrupt));
  } else {
    std::printf("beltforced: parameters from %s: record seq %u, %u values applied, %u skipped\n", store_.path().c_str(),
                lr.seq, lr.applied, lr.skipped);
  }
  if (!apply_parameters(node_->params(), true)) return false;
  applied_generation_ = node_->generation();
  {
    const auto nf = node_->filters();
    const std::array<hal::CanFilter, 3> filters{sensing::ati::base_filter(ati_cfg_.base_id), nf[0], nf[1]};
    if (can_.set_filters(filters) != hal::IoResult::Ok) {
      std::fprintf(stderr, "beltforced: CAN: setting the acceptance filters failed (errno %d)\n", can_.last_errno());
      return false;
    }
  }
  rsi::LinkConfig lc;
  lc.robot = opt_.robot;
  lc.sen_type.set(opt_.sen_type);
  lc.session = session_config();
  link_.emplace(udp_, lc, &cell_.faults);

  // signals arrive as events of the loop, never as asynchronous handlers
  sigset_t set;
  sigemptyset(&set);
  for (int s : {SIGTERM, SIGINT, SIGUSR1}) sigaddset(&set, s);
  if (sigprocmask(SIG_BLOCK, &set, nullptr) < 0 || (signal_fd_ = signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC)) < 0) {
    std::fprintf(stderr, "beltforced: signalfd: %s\n", std::strerror(errno));
    return false;
  }
  epoll_fd_ = epoll_create1(EPOLL_CLOEXEC);
  for (int fd : {can_.fd(), udp_.fd(), signal_fd_}) {
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.fd = fd;
    if (epoll_fd_ < 0 || epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, fd, &ev) < 0) {
      std::fprintf(stderr, "beltforced: epoll: %s\n", std::strerror(errno));
      return false;
    }
  }
  if (!watchdog_.start(opt_.watchdog_timeout_ms)) {
    std::fprintf(stderr, "beltforced: watchdog start failed\n");
    return false;
  }
  if (!watchdog_.note().empty()) std::fprintf(stderr, "beltforced: warning: %s\n", watchdog_.note().c_str());
  if (watchdog_.caused_last_reset()) {
    cell_.faults.raise(Fault::WatchdogReset);
    std::fprintf(stderr, "beltforced: warning: the last stop was a watchdog expiry (fault %u)\n",
                 static_cast<unsigned>(Fault::WatchdogReset));
  }
  const std::uint64_t now = clock_.now_ns();
  tick_ = TickSchedule(ati_cfg_.poll_period_ns, now);
  ati_->start(now);
  if (opt_.stats_interval_s) next_stats_ns_ = now + std::uint64_t{opt_.stats_interval_s} * 1'000'000'000u;
  std::printf("beltforced: serving RSI on %s:%u for robot %s, sensor on %s base 0x%02x, CANopen node 0x%02x, cycle %u us\n",
              hal::format_ipv4(udp_.local().ipv4).c_str(), udp_.local().port, hal::format_ipv4(opt_.robot.ipv4).c_str(),
              opt_.can_interface.c_str(), opt_.sensor_base_id, node_->node_id(), params_.cell.cycle_us);
  std::fflush(stdout);
  return true;
}

int Daemon::run() {
  std::array<epoll_event, 8> evs{};
  while (!done_) {
    // Sleep until the next tick or an event (tick_schedule.hpp: a hard hrtimer for a SCHED_FIFO
    // task on PREEMPT_RT, where a timerfd would wait for the softirq thread).
    const std::uint64_t wait = tick_.wait_ns(clock_.now_ns());
    const timespec ts{static_cast<time_t>(wait / 1'000'000'000u), static_cast<long>(wait % 1'000'000'000u)};
    const int n = epoll_pwait2(epoll_fd_, evs.data(), static_cast<int>(evs.size()), &ts, nullptr);
    if (n < 0) {
      if (errno == EINTR) continue;
      std::fprintf(stderr, "beltforced: epoll_pwait2: %s\n", std::strerror(errno));
      return 1;
    }
    const std::uint64_t now = clock_.now_ns();
    for (int i = 0; i < n; ++i) {
      const int fd = evs[static_cast<std::size_t>(i)].data.fd;
      if (fd == udp_.fd()) on_rsi(now);
      else if (fd == can_.fd()) pump_can(now);
      else if (fd == signal_fd_) on_signals();
    }
    // The tick runs when due, whatever woke the loop: a stream of CAN frames or robot packets
    // cannot starve the sensor polling, the node's timers or the watchdog kick.
    if (const std::uint64_t t = clock_.now_ns(); tick_.due(t)) on_timer(t);
    if (stopping_ && clock_.now_ns() >= stop_deadline_ns_) done_ = true;  // the robot was silent
  }
  watchdog_.stop();
  std::printf("beltforced: stopped\n");
  print_status();  // final figures: loop, RSI, sensor, CAN, latched fault
  return 0;
}

void Daemon::on_signals() {
  signalfd_siginfo si{};
  while (::read(signal_fd_, &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
    if (si.ssi_signo == SIGUSR1) {
      print_status();
    } else if (!stopping_) {
      stopping_ = true;
      stop_deadline_ns_ = clock_.now_ns() + kStopGraceNs;
      std::printf("beltforced: %s: safe stop (zero correction on the next packet, then exit)\n", strsignal(static_cast<int>(si.ssi_signo)));
      std::fflush(stdout);
    }
  }
}

// The bus is shared: the parameter node takes what is addressed to it, the driver the rest (the
// kernel filter already passed only the sensor's 16 IDs, NMT and this node's SDO requests).
void Daemon::pump_can(std::uint64_t now) {
  hal::CanFrame f;
  for (int k = 0; k < 64 && can_.receive(f) == hal::IoResult::Ok; ++k)
    if (!node_->handle_frame(f, now)) ati_->on_frame(f, now);
  hal::CanFrame tx;
  if (ati_->next_tx(now, tx) && can_.send(tx) != hal::IoResult::Ok) ati_->tx_refused();
  const hal::CanStatus cs = can_.status();
  if (cs.state == hal::CanBusState::BusOff && last_can_.state != hal::CanBusState::BusOff) cell_.faults.raise(Fault::CanBusOff);
  if (cs.state == hal::CanBusState::ErrorPassive && last_can_.state != hal::CanBusState::ErrorPassive)
    cell_.faults.raise(Fault::CanErrorPassive);
  if (cs.rx_overflows != last_can_.rx_overflows) cell_.faults.raise(Fault::CanRxOverflow);
  last_can_ = cs;
}

void Daemon::on_timer(std::uint64_t now) {
  pump_can(now);
  while (ati_->pop(sample_)) have_sample_ = true;
  node_->tick(now);
  if (node_->generation() != applied_generation_) {  // SDO write, restore or node reset
    applied_generation_ = node_->generation();
    apply_parameters(node_->params(), false);
  }
  const std::uint64_t cycle_ns = std::uint64_t{params_.cell.cycle_us} * 1000u;
  if (last_packet_ns_ != 0 && now > last_packet_ns_ + cycle_ns) {
    const auto missing = static_cast<std::uint32_t>((now - last_packet_ns_) / cycle_ns);
    // (past the session gap the robot has stopped RSI: the next packet opens a new session)
    if (missing > gap_cycles_reported_ && !rsi::silent_too_long(link_->config().session, link_->session(), now)) {
      app::on_rsi_gap(params_.cell, cell_, missing);
      gap_cycles_reported_ = missing;
    }
  }
  // A fault latched between packets (the sensor driver's, a CAN fault) takes the cell to FAULT
  // now, not at the next robot packet: the PLC sees it and can reset it before RSI starts.
  app::react_to_latch(cell_);
  if (cell_.faults.latched() != last_latched_) {  // said once, when it latches (and when it clears)
    last_latched_ = cell_.faults.latched();
    std::printf("beltforced: %s fault %u %s (state %u)\n", last_latched_ == Fault::None ? "cleared" : "latched",
                static_cast<unsigned>(last_latched_), fault_name(last_latched_), static_cast<unsigned>(cell_.sm.state));
    std::fflush(stdout);
  }
  // The watchdog proves the loop runs; a latched fault does not stop the kicks (the cell's own
  // reaction handles it), a stuck loop does.
  watchdog_.kick();
  if (next_stats_ns_ != 0 && now >= next_stats_ns_) {
    print_status();
    next_stats_ns_ = now + std::uint64_t{opt_.stats_interval_s} * 1'000'000'000u;
  }
}

void Daemon::on_rsi(std::uint64_t t_wake) {
  // Bounded per wake-up (epoll is level-triggered: what is left wakes the loop again), so a flood
  // of datagrams cannot keep the loop from its tick.
  for (int k = 0; k < kMaxDatagramsPerWake; ++k) {
    // The link tells a new RSI session (firmware/rsi/rsi_session.hpp: silence, a new source port,
    // an IPOC that went back or jumped) and restarts itself, so old RSI's greeting is taken.
    const rsi::PollResult r = link_->poll(t_wake);
    if (r.event == rsi::LinkEvent::Idle) return;
    if (r.session != rsi::SessionTrigger::None) on_new_session(r.session);
    if (r.event != rsi::LinkEvent::Packet) continue;  // a greeting, or counted by the link under its fault

    stats_.record_packet(t_wake);
    last_packet_ns_ = t_wake;
    gap_cycles_reported_ = 0;

    pump_can(t_wake);  // frames that arrived with the packet
    while (ati_->pop(sample_)) have_sample_ = true;
    const rsi::RobPacket& p = link_->packet();
    app::CellInputs in;
    in.robot_pose = p.rist;
    in.robot_delay_present = p.has(rsi::kDelay);
    in.robot_delay = p.delay;
    in.last_step_us = stats_.telemetry().latency_last_us;
    if (have_sample_) {
      in.force.belt = sensing::compensate(gravity_, sample_.wrench, p.rist);
      in.force.health.valid = true;
      const std::uint64_t age = t_wake > sample_.t_ns ? (t_wake - sample_.t_ns) / 1000u : 0;
      in.force.health.age_us = age > UINT32_MAX ? UINT32_MAX : static_cast<std::uint32_t>(age);
      in.force.health.status = sample_.status;
      in.force.health.saturated = saturated(sample_);
    }
    const app::CellOutputs out = app::step(params_.cell, model_, cell_, in);
    if (out.tare_requested) ati_->tare(false);
    last_out_ = out;
    correction_mm_ = correction_mm_ + out.step_belt_mm;

    rsi::SenReply reply;
    reply.rkorr = out.rkorr;
    reply.stop = out.stop;
    if (stopping_) {
      reply.rkorr = Pose6{};
      reply.stop = opt_.stop_robot_on_exit;
      done_ = true;
    }
    link_->reply(reply);
    stats_.record_reply(clock_.now_ns() - t_wake);
    if (done_) return;
  }
}

// The robot's POSCORR total restarted at 0 with RSI_ON: the limiter's copy restarts with it (the
// first session starts from app::init's zero), and so do the packet-interval statistics. A new
// session while correcting latches RsiSessionRestarted (Hold): the cell answers with <Stop> and
// --approach-on-start does not approach again until a reset.
void Daemon::on_new_session(rsi::SessionTrigger why) {
  if (why != rsi::SessionTrigger::First) {
    if (const Fault f = app::restart_session(cell_); f != Fault::None)
      std::fprintf(stderr, "beltforced: new RSI session while correcting: fault %u %s (hold, stop)\n",
                   static_cast<unsigned>(f), fault_name(f));
    stats_.new_session();
  }
  correction_mm_ = q16{};
  if (opt_.approach_on_start && !stopping_) {
    const bool on = app::command(params_.cell, cell_, app::Command{app::CommandKind::Enable, q16::one()});
    const bool go = app::command(params_.cell, cell_, app::Command{app::CommandKind::Approach, q16{}});
    std::printf("beltforced: RSI session start: enable %s, approach %s\n", on ? "ok" : "refused", go ? "ok" : "refused");
  }
}

rsi::SessionConfig Daemon::session_config() const {
  rsi::SessionConfig s = params_.cell.rsi.session;  // 0x2504-0x2506 (docs/parameters.md)
  s.cycle_us = params_.cell.cycle_us;
  return s;
}

void Daemon::print_status() const {
  const rsi::LinkCounters& lc = link_->counters();
  const auto& as = ati_->stats();
  const hal::CanStatus cs = can_.status();
  std::printf("%s", stats_.report().c_str());
  std::printf("tick: period_us=%llu ticks=%llu missed=%llu\n", static_cast<unsigned long long>(tick_.period_ns() / 1000u),
              static_cast<unsigned long long>(tick_.ticks()), static_cast<unsigned long long>(tick_.missed()));
  std::printf("rsi: datagrams=%u accepted=%u replies=%u wrong_peer=%u malformed=%u oversize=%u send_errors=%u "
              "missing_ipoc=%u out_of_range=%u greetings=%u\n",
              lc.datagrams, lc.accepted, lc.replies, lc.wrong_peer, lc.malformed, lc.oversize, lc.send_errors, lc.missing_ipoc,
              lc.out_of_range, lc.greetings);
  // The robot's own count of cycles it had no in-time reply for (<Delay D>, restarts with RSI_ON).
  // Sessions by what opened them (rsi_session.hpp); the first one is in sessions only.
  const rsi::SessionState& ss = link_->session();
  std::printf("robot: sessions=%u delay_this_session=%u delay_total=%u new_by_silence=%u new_by_port=%u "
              "new_by_ipoc_back=%u new_by_ipoc_jump=%u ipoc_reordered=%u ipoc_untrusted=%u\n",
              ss.n.sessions, ss.delay, rsi::delay_total(ss), ss.n.silence, ss.n.source_port, ss.n.ipoc_back,
              ss.n.ipoc_jump, ss.n.ipoc_reordered, ss.ipoc_untrusted ? 1u : 0u);
  std::printf("ati: state=%u requests=%u samples=%u untrusted=%u dropped=%u startups=%u\n",
              static_cast<unsigned>(ati_->state()), as.requests, as.samples, as.untrusted, as.dropped, as.startups);
  std::printf("can: state=%u tec=%u rec=%u error_frames=%u bus_off=%u rx_overflows=%u\n", static_cast<unsigned>(cs.state),
              cs.tx_errors, cs.rx_errors, cs.error_frames, cs.bus_off_count, cs.rx_overflows);
  std::printf("canopen: node 0x%02x nmt=%u refused_writes=%u store_failures=%u\n", node_->node_id(),
              static_cast<unsigned>(node_->nmt_state()), node_->refused_writes(), node_->store_failures());
  std::printf("cell: latched fault %u %s\n", static_cast<unsigned>(cell_.faults.latched()), fault_name(cell_.faults.latched()));
  std::fflush(stdout);
}

}  // namespace bf::linuxrt

namespace bf::linuxrt {

bool CellGlue::command(const app::Command& cmd) {
  bool tare = false;
  const bool ok = app::command(d->params_.cell, d->cell_, cmd, &tare);
  if (ok && tare) d->ati_->tare(false);  // Tare is accepted only in IDLE: out of contact
  return ok;
}

params::CellStatus CellGlue::status() const {
  params::CellStatus s;
  s.state = d->cell_.sm.state;
  s.correcting = app::correcting(d->cell_.sm);
  s.latched = d->cell_.faults.latched();
  s.force_n = d->last_out_.f_normal_n;
  s.correction_mm = d->correction_mm_;
  s.f_ref_now_n = d->cell_.f_ref_now_n;
  const LoopTelemetry& t = d->stats_.telemetry();
  s.loop_us = static_cast<std::uint16_t>(t.latency_last_us > 65535 ? 65535 : t.latency_last_us);
  s.loop_max_us = static_cast<std::uint16_t>(t.latency_max_us > 65535 ? 65535 : t.latency_max_us);
  s.overruns = t.late_replies;
  s.faults = &d->cell_.faults;
  return s;
}

}  // namespace bf::linuxrt
