// The seeded fault-injection soak of the whole cell (issue 14; docs/soak.md).
//
// One cell runtime (firmware/runtime/cell_runtime.hpp) on the virtual HAL, in lockstep: the real
// ATI driver on a VirtualCanBus talking to the NETCANOEM emulator, the CANopen node on the same bus
// with a PLC port beside it, the RSI link on a VirtualDatagramNet answering the KUKA emulator
// (4 ms cycles), the parameter set in a VirtualParamStore. The contact is a spring between the
// robot's actual Z and a belt surface 1 mm below the programmed start pose.
//
// Each cycle random faults may start (several at once): sensor silence, garbage on the sensor's
// CAN IDs (junk frames, wrong DLC, swapped / missing SG frames, an RX flood), CAN bus-off and
// error-passive, gage saturation and critical status, RSI loss, late / duplicate / reordered /
// malformed / foreign packets, robot session restarts; and the PLC writes parameters over SDO
// (valid live, valid not live, invalid), stores (0x1010) and restores (0x1011), with power cuts
// during the save (VirtualParamStore::cut_power_in_next_save, then the runtime is destroyed and
// re-created on the same store). The PLC recovers the cell as a PLC would (NMT, cmd reset,
// enable, approach), so the faults keep hitting every state.
//
// Invariants, checked every cycle (every main-loop pass), counted, the first few printed:
//   limits        every reply's RKorr within max_step, the cell's running total (per RSI session,
//                 restarted where the cell restarts it) within max_total;
//   fresh_force   no correction toward the belt while the sample in use is older than
//                 sensor_timeout_us (or there is none), while the cell is in FAULT, while the
//                 emulator has not sent a clean sample for sensor_timeout_us, or while it has been
//                 sending saturated / critical samples for 5 ms;
//   fault_report  every latched fault: FAULT with the reaction of docs/fault-sequence.md (its
//                 first table) / docs/cell-loop.md at once, and an EMCY with its number on the PLC
//                 port within kEmcyBoundNs;
//   power_cut     after a power cut the node's set is exactly the one stored before, or the one
//                 being stored (and no StoreCorrupt);
//   answered      every well-formed packet from the configured robot answered in the main-loop
//                 pass it arrived in, echoing its IPOC; a malformed or foreign one never answered;
//   param_write   a valid live write accepted, a not-live one refused with 0x08000022 while the
//                 cell corrects and accepted otherwise, an invalid one refused with an abort; an
//                 accepted write is in the set, a refused one changed nothing.
#include <algorithm>
#include <array>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "firmware/canopen/object_dictionary.hpp"
#include "firmware/params/param_record.hpp"
#include "firmware/params/param_rules.hpp"
#include "firmware/rsi/rsi_number.hpp"
#include "firmware/runtime/cell_runtime.hpp"
#include "firmware/sensing/ati_protocol.hpp"
#include "firmware/sensing/frames.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "hal/virtual/virtual_clock.hpp"
#include "hal/virtual/virtual_datagram.hpp"
#include "hal/virtual/virtual_param_store.hpp"
#include "hal/virtual/virtual_watchdog.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"
#include "tests/common/fault_sequence_spec.hpp"

namespace {

using namespace bf;
using app::CellState;
using fx::q16;

using Runtime = runtime::CellRuntime<hal::VirtualCanPort, hal::VirtualDatagramPort, hal::VirtualClock,
                                     hal::VirtualParamStore, hal::VirtualWatchdog>;

constexpr hal::Endpoint kCell{0x0A000001, 49152};  // 10.0.0.1
constexpr std::uint32_t kRobotIp = 0x0A000002;     // 10.0.0.2
constexpr std::uint32_t kForeignIp = 0x0A000063;   // 10.0.0.99: not the robot
constexpr std::array<std::uint16_t, 3> kRobotPorts{49152, 49153, 49154};
constexpr std::uint64_t kCycleNs = 4'000'000;
constexpr std::uint64_t kEmcyBoundNs = 24'000'000;  // 6 cycles
constexpr double kSurfaceZ = 799.0;                 // the robot starts at Z 800, 1 mm above the belt
constexpr double kStiffness = 15.0;                 // N/mm

// ---------------------------------------------------------------------------------------------
// What is injected (counted per kind; --require-coverage wants every one at least once).
enum Kind : int {
  kSensorSilence, kSensorGarbage, kCanRxFlood, kCanBusOff, kCanErrorPassive, kAtiSaturation, kAtiCritical,
  kRsiLoss, kRsiLate, kRsiDuplicate, kRsiReorder, kRsiMalformed, kRsiForeign, kRobotRestart,
  kWriteLive, kWriteNotLive, kWriteInvalid, kStore, kStoreCut, kRestore, kPowerCut, kNmtReset, kKinds
};
constexpr const char* kKindNames[kKinds] = {
    "sensor_silence", "sensor_garbage", "can_rx_flood", "can_bus_off", "can_error_passive", "ati_saturation",
    "ati_critical_status", "rsi_loss", "rsi_late", "rsi_duplicate", "rsi_reorder", "rsi_malformed", "rsi_foreign_peer",
    "robot_session_restart", "sdo_write_live", "sdo_write_not_live", "sdo_write_invalid", "store_0x1010",
    "store_with_power_cut", "restore_0x1011", "power_cut", "nmt_reset_node"};

enum Inv : int { kLimits, kFreshForce, kFaultReport, kPowerCutInv, kAnswered, kParamWrite, kInvs };
constexpr const char* kInvNames[kInvs] = {"limits (RKorr step and total)", "fresh_force (no press without a fresh force)",
                                          "fault_report (EMCY and reaction)", "power_cut (old or new set)",
                                          "answered (every good packet in its pass)", "param_write (SDO rules)"};

constexpr const char* kStateNames[6] = {"IDLE", "APPROACH", "FORCE", "RETRACT", "FAULT", "OFF (power cut)"};

struct Options {
  std::uint64_t cycles = 30000;
  std::uint64_t seed = 1;
  int substeps = 8;  // main-loop passes per 4 ms cycle
  bool require_coverage = false;
  int max_print = 10;
  std::uint64_t progress = 0;  // print a line every N cycles (0: never)
  std::string spec = std::string(BF_SOURCE_DIR) + "/docs/fault-sequence.md";
  bool pass_learning = false;  // the start set with control.pass_learning on
};

const char* fault_name(Fault f) {
  const FaultInfo* i = fault_info(f);
  return i ? i->name.data() : "?";
}
const char* reaction_name(Reaction r) { return r == Reaction::Retract ? "retract" : (r == Reaction::Hold ? "hold" : "count"); }

// The cell's start set: the defaults with the robot's address (any source port: the robot opens a
// new socket at each RSI_ON) and the spring's stiffness.
params::ParamSet soak_params() {
  params::ParamSet p = params::default_param_set();
  p.cell.rsi.robot = hal::Endpoint{kRobotIp, 0};
  p.cell.contact_stiffness_n_per_mm = q16::from_int(15);
  return p;
}

std::vector<std::uint8_t> record_of(const params::ParamSet& p) {
  std::vector<std::uint8_t> r(params::kMaxRecord);
  r.resize(params::encode_record(p, 0, std::span<std::uint8_t>(r)));
  return r;
}

// ---------------------------------------------------------------------------------------------
class Soak {
 public:
  explicit Soak(const Options& o) : o_(o), rng_(o.seed), substep_ns_(kCycleNs / static_cast<std::uint64_t>(o.substeps)) {
    cell_can_ = bus_->attach();
    sensor_can_ = bus_->attach();
    plc_can_ = bus_->attach();
    junk_can_ = bus_->attach();
    const hal::CanFilter none{0x7FF, 0x7FF};  // the junk node hears nothing (no 0x7FF on this bus)
    (void)junk_can_->set_filters(std::span<const hal::CanFilter>(&none, 1));
    // The PLC hears the node's frames only (EMCY, TPDOs, SDO answers, heartbeat: 0x?90 for node 0x10),
    // as a PLC's CAN interface is set up: a flood on the sensor's IDs does not overflow it.
    const hal::CanFilter node_frames{params::default_param_set().canopen.node_id, 0x07F};
    (void)plc_can_->set_filters(std::span<const hal::CanFilter>(&node_frames, 1));
    cell_udp_ = net_->bind(kCell);
    for (std::size_t i = 0; i < kRobotPorts.size(); ++i) robot_udp_[i] = net_->bind(hal::Endpoint{kRobotIp, kRobotPorts[i]});
    emulators::AtiEmulatorConfig ec;
    ec.gage_offset = {};  // no tare needed for a true force (the PLC still tares now and then)
    ec.seed = o.seed * 7919u + 1u;
    sensor_ = std::make_unique<emulators::AtiSensorEmulator>(ec, [this](double) { return wrench(); });
    load_spec();
    params::ParamSet p = soak_params();
    p.cell.pass_learning.enabled = o.pass_learning;
    std::array<std::uint8_t, params::kMaxRecord> rec{};
    const std::size_t n = params::encode_record(p, 1, std::span<std::uint8_t>(rec));
    (void)store_.save(std::span<const std::uint8_t>(rec.data(), n));
    power_on();
    start_robot(false);
  }

  int run() {
    const auto w0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    for (cycle_ = 0; cycle_ < o_.cycles; ++cycle_) {
      one_cycle();
      if (o_.progress != 0 && (cycle_ + 1) % o_.progress == 0) {
        std::uint64_t v = 0;
        for (auto x : viol_) v += x;
        std::printf("  cycle %" PRIu64 ": %" PRIu64 " violations, %" PRIu64 " latches\n", cycle_ + 1, v, latches_);
        std::fflush(stdout);
      }
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    if (cell_) accumulate_counts();
    return report(wall, cpu);
  }

 private:
  // ---- the world ------------------------------------------------------------------------------
  emulators::WrenchSi wrench() {
    const auto& a = robot_ ? robot_->actual() : kStart;
    const double z = a[2];
    true_force_ = z < kSurfaceZ ? kStiffness * (kSurfaceZ - z) : 0.0;
    // The belt pushes along +Z of the base, seen in the sensor frame of the present orientation.
    const Rot3 r = sensing::rot_from_kuka_abc(q16::from_double(a[3]), q16::from_double(a[4]), q16::from_double(a[5]));
    emulators::WrenchSi w{};
    for (std::size_t i = 0; i < 3; ++i) w[i] = r.m[2][i].to_double() * true_force_;
    return w;
  }

  // ---- random helpers -------------------------------------------------------------------------
  std::uint64_t uni(std::uint64_t a, std::uint64_t b) { return std::uniform_int_distribution<std::uint64_t>(a, b)(rng_); }
  double unid(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  bool chance(double p) { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < p; }

  void violate(Inv i, const char* fmt, ...) __attribute__((format(printf, 3, 4))) {
    ++viol_[i];
    if (printed_ >= o_.max_print) return;
    ++printed_;
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    std::printf("VIOLATION [%s] cycle %" PRIu64 " (t %.3f s, state %s): %s\n", kInvNames[i], cycle_,
                static_cast<double>(clock_.now_ns()) * 1e-9, cell_ ? app::to_string(state()) : "off", buf);
  }

  CellState state() const { return cell_->loop_state().sm.state; }
  bool retracting() const { return cell_->loop_state().sm.fault_retracting; }
  bool correcting() const { return app::correcting(cell_->loop_state().sm); }

  void inject(Kind k) {
    ++injected_[k];
    injected_in_[k][cell_ ? static_cast<int>(state()) : 5]++;
  }

  // ---- the spec: docs/fault-sequence.md's first table ----------------------------------------
  void load_spec() {
    const auto table = testspec::fault_sequence_spec(o_.spec);
    if (table.empty()) {
      std::printf("cannot read the fault table of %s\n", o_.spec.c_str());
      std::exit(2);
    }
    for (const auto& [step, row] : table) {
      if (row.fault.empty() || row.fault[0] < '0' || row.fault[0] > '9') continue;  // "none: ..." rows
      const auto code = static_cast<Fault>(std::stoi(row.fault));
      const Reaction r = row.reaction == "retract" ? Reaction::Retract : (row.reaction == "hold" ? Reaction::Hold : Reaction::Count);
      spec_[code] = r;
      const FaultInfo* info = fault_info(code);
      if (info == nullptr || info->reaction != r) {
        std::printf("docs/fault-sequence.md row '%s' (%s, %s) disagrees with firmware/faults/faults.hpp\n", step.c_str(),
                    row.fault.c_str(), row.reaction.c_str());
        ++viol_[kFaultReport];
      }
    }
  }

  // The reaction docs/fault-sequence.md (for its faults) and docs/cell-loop.md state for a fault
  // latched in `from`: a Retract fault raised in IDLE holds (IDLE sends no correction); a
  // CorrectionLimit hit by a retract holds (it cannot back off further).
  Reaction expected_reaction(Fault f, CellState from) const {
    const auto it = spec_.find(f);
    const FaultInfo* info = fault_info(f);
    Reaction r = it != spec_.end() ? it->second : (info ? info->reaction : Reaction::Count);
    if (r == Reaction::Retract && from == CellState::Idle) r = Reaction::Hold;
    if (f == Fault::CorrectionLimit && from == CellState::Retract) r = Reaction::Hold;
    return r;
  }

  // ---- power ---------------------------------------------------------------------------------
  void power_on() {
    hal::CanFrame f;
    while (cell_can_->receive(f) == hal::IoResult::Ok) {
    }
    std::array<std::uint8_t, 2048> buf{};
    hal::Endpoint from{};
    while (cell_udp_->receive(std::span<std::uint8_t>(buf), from) != 0) {
    }
    cell_ = std::make_unique<Runtime>(*cell_can_, *cell_udp_, clock_, store_, wd_);
    (void)cell_->boot();
    ++boots_;
    prev_latched_ = cell_->faults().latched();
    prev_state_ = state();
    link_sessions_ = 0;
    totals_ = {};
    pending_emcy_.clear();
    need_nmt_start_ = true;
    tared_ = false;
    sdo_.reset();
    plc_queue_.clear();
    if (!candidates_.empty()) {
      const std::vector<std::uint8_t> now = record_of(cell_->node().params());
      bool match = false;
      for (const auto& c : candidates_) match = match || c == now;
      if (!match) violate(kPowerCutInv, "after the reboot the node's set is neither the one stored before nor the one being stored");
      if (cell_->node().store_corrupt()) violate(kPowerCutInv, "StoreCorrupt after a power cut");
      candidates_.clear();
      ++power_checks_;
    }
  }

  void power_cut(std::vector<std::vector<std::uint8_t>> candidates) {
    inject(kPowerCut);
    accumulate_counts();
    cell_.reset();
    candidates_ = std::move(candidates);
    if (robot_) robot_->finish();  // the robot's RSI times out while the cell is dark; it starts again later
    wire_.clear();
    reboot_at_ = cycle_ + uni(10, 60);
  }

  void accumulate_counts() {
    for (const auto& i : kFaultTable) fault_counts_[i.code] += cell_->faults().count(i.code);
  }

  // ---- the robot -----------------------------------------------------------------------------
  void start_robot(bool injected) {
    emu::RobotEmulatorConfig rc;
    rc.holdon = false;  // the shipped robot config (HOLDON="0")
    // A new RSI session the cell can tell: another source port, or an IPOC that jumped or restarted.
    std::uint64_t ipoc = robot_ ? robot_->ipoc() : 4208862;
    const std::size_t port = robot_ ? (chance(0.5) ? (robot_port_ + 1) % kRobotPorts.size() : robot_port_) : 0;
    if (robot_ && port == robot_port_) ipoc = chance(0.7) ? ipoc + uni(101, 100000) * 4 : uni(1000, 100000);
    else if (robot_) ipoc += uni(1, 400) * 4;
    rc.ipoc_start = ipoc;
    robot_port_ = port;
    robot_ = std::make_unique<emu::RobotEmulator>(rc);
    wire_.clear();
    held_.reset();
    robot_restart_at_ = 0;
    if (injected) inject(kRobotRestart);
  }

  struct WireItem {
    std::uint64_t due = 0;  // main-loop pass (global index)
    std::uint64_t order = 0;
    std::string bytes;
    hal::Endpoint from{};
    enum Expect : std::uint8_t { Answer, NoAnswer, Either } expect = Answer;
    std::string ipoc;
  };

  void put_wire(std::string bytes, std::uint64_t due, WireItem::Expect e, const std::string& ipoc, hal::Endpoint from) {
    WireItem w;
    w.due = due;
    w.order = wire_order_++;
    w.bytes = std::move(bytes);
    w.from = from;
    w.expect = e;
    w.ipoc = ipoc;
    wire_.push_back(std::move(w));
  }

  static std::string ipoc_of(const std::string& p) {
    const auto b = p.find("<IPOC>"), e = p.find("</IPOC>");
    return b == std::string::npos || e == std::string::npos ? std::string() : p.substr(b + 6, e - b - 6);
  }

  // This cycle's packet from the robot, through the injected network faults.
  void robot_send() {
    if (!robot_ || !robot_->running()) return;
    std::string pkt = robot_->next_packet();
    const std::string ipoc = ipoc_of(pkt);
    const hal::Endpoint from{kRobotIp, kRobotPorts[robot_port_]};
    const std::uint64_t first = pass_ + 1;  // the cycle's first main-loop pass
    const auto S = static_cast<std::uint64_t>(o_.substeps);
    if (held_) {  // a reordered packet: the previous cycle's, after this one
      put_wire(held_->bytes, first + 1, WireItem::Answer, held_->ipoc, held_->from);
      held_.reset();
    }
    if (cycle_ < loss_until_) return;  // lost on the wire (the robot counts the cycle late)
    if (cycle_ < late_until_) {
      put_wire(pkt, late_next_cycle_ ? first + S : first + uni(1, S - 1), WireItem::Answer, ipoc, from);
      return;
    }
    if (chance(1.0 / 900)) {
      inject(kRsiMalformed);
      std::string bad = pkt;
      WireItem::Expect e = WireItem::NoAnswer;
      switch (uni(0, 5)) {
        case 0: bad.resize(uni(1, pkt.size() - 8)); break;  // truncated
        case 1: {                                           // a bad IPOC
          static constexpr const char* kBad[] = {"12a34", "-5", "0x10", "", "123456789012345678901234", "99999999999999999999"};
          const auto b = bad.find("<IPOC>") + 6, e2 = bad.find("</IPOC>");
          bad.replace(b, e2 - b, kBad[uni(0, 5)]);
          break;
        }
        case 2: bad.replace(bad.rfind("</Rob>"), 6, "</Rxb>"); break;  // unbalanced
        case 3: {                                                      // garbage
          bad.resize(uni(1, 300));
          for (auto& c : bad) c = static_cast<char>(uni(0, 255));
          if (bad.rfind("<Rob", 0) == 0) bad[0] = 'x';
          break;
        }
        case 4: bad.insert(bad.find("<IPOC>"), std::string(1100, ' ')); break;  // oversize
        case 5:                                                                   // one byte flipped anywhere
          bad[uni(0, bad.size() - 1)] ^= static_cast<char>(1u << uni(0, 7));
          e = WireItem::Either;
          break;
      }
      put_wire(bad, first, e, ipoc, from);
      return;
    }
    if (chance(1.0 / 1500)) {  // the same packet from a foreign address too (never answered)
      inject(kRsiForeign);
      put_wire(pkt, first + uni(1, S - 1), WireItem::NoAnswer, ipoc, hal::Endpoint{kForeignIp, 49152});
    }
    if (chance(1.0 / 900)) {
      inject(kRsiDuplicate);
      put_wire(pkt, first, WireItem::Answer, ipoc, from);
      put_wire(pkt, first + uni(1, S - 1), WireItem::Answer, ipoc, from);
      return;
    }
    if (chance(1.0 / 900)) {
      inject(kRsiReorder);
      WireItem h;
      h.bytes = pkt;
      h.ipoc = ipoc;
      h.from = from;
      held_ = h;
      return;
    }
    put_wire(pkt, first, WireItem::Answer, ipoc, from);
  }

  // ---- faults: start and end ----------------------------------------------------------------
  void schedule_faults() {
    auto& ef = sensor_->faults();
    const bool on = cell_ != nullptr;
    // ends
    if (silence_until_ != 0 && cycle_ >= silence_until_) {
      ef.no_answer = 0;
      silence_until_ = 0;
    }
    if (garbage_until_ != 0 && cycle_ >= garbage_until_) garbage_until_ = 0;
    if (busoff_until_ != 0 && cycle_ >= busoff_until_) {
      cell_can_->force_bus_off(false);
      busoff_until_ = 0;
    }
    if (passive_until_ != 0 && cycle_ >= passive_until_) {
      cell_can_->inject_error_counters(0, 0);
      passive_until_ = 0;
    }
    if (saturate_until_ != 0 && cycle_ >= saturate_until_) {
      ef.saturate_gage = -1;
      saturate_until_ = 0;
    }
    if (critical_until_ != 0 && cycle_ >= critical_until_) {
      ef.status_bits = 0;
      critical_until_ = 0;
    }
    if (!on) return;
    // starts (each kind independent: they overlap)
    // The same rate in every state, four times it in RETRACT (the shortest state: it must be hit too).
    const double p = (on && state() == CellState::Retract ? 4.0 : 1.0) / 2500;
    if (silence_until_ == 0 && chance(p)) {
      inject(kSensorSilence);
      ef.no_answer = emulators::AtiFaultInjection::kForever;
      silence_until_ = cycle_ + (chance(0.3) ? uni(1, 4) : uni(5, 40));
    }
    if (garbage_until_ == 0 && chance(p)) {
      inject(kSensorGarbage);
      garbage_until_ = cycle_ + uni(1, 25);
      ef.wrong_dlc = static_cast<std::uint32_t>(uni(0, 2));
      ef.swap_frames = static_cast<std::uint32_t>(uni(0, 2));
      ef.drop_frame2 = static_cast<std::uint32_t>(uni(0, 2));
    }
    if (chance(p / 2)) {
      inject(kCanRxFlood);
      flood_ = true;
    }
    if (busoff_until_ == 0 && chance(p)) {
      inject(kCanBusOff);
      cell_can_->force_bus_off(true);
      busoff_until_ = cycle_ + uni(1, 30);
    }
    if (passive_until_ == 0 && busoff_until_ == 0 && chance(p)) {
      inject(kCanErrorPassive);
      cell_can_->inject_error_counters(static_cast<std::uint16_t>(uni(0, 100)), static_cast<std::uint16_t>(uni(128, 200)));
      passive_until_ = cycle_ + uni(5, 100);
    }
    if (saturate_until_ == 0 && chance(p)) {
      inject(kAtiSaturation);
      ef.saturate_gage = static_cast<int>(uni(0, 5));
      saturate_until_ = cycle_ + uni(1, 20);
      dirty_answers_ = 0;
    }
    if (critical_until_ == 0 && chance(p)) {
      inject(kAtiCritical);
      static constexpr std::uint16_t kBits[] = {1u << 1, 1u << 2, 1u << 3, 1u << 4, 1u << 5, 1u << 6, 1u << 7, 1u << 11, 1u << 12};
      ef.status_bits = kBits[uni(0, 8)];
      critical_until_ = cycle_ + uni(1, 20);
      dirty_answers_ = 0;
    }
    if (robot_ && robot_->running()) {
      if (cycle_ >= loss_until_ && chance(p)) {
        inject(kRsiLoss);
        loss_until_ = cycle_ + (chance(0.6) ? uni(1, 20) : uni(20, 160));
      }
      if (cycle_ >= late_until_ && chance(p)) {
        inject(kRsiLate);
        // Every other injection is a whole cycle late for longer than the Delay limit (10): the
        // RsiLate reaction is then seen in every soak, not only when the dice allow it.
        late_next_cycle_ = !late_next_cycle_;
        late_until_ = cycle_ + (late_next_cycle_ ? uni(12, 30) : uni(3, 30));
      }
      if (chance(p / 1.5)) start_robot(true);
    }
  }

  // Junk on the sensor's CAN IDs (the base ID's 16 opcodes), from a node of its own.
  void junk(int n) {
    const std::uint8_t base = cell_ ? cell_->config().ati.base_id : sensing::ati::kDefaultBaseId;
    for (int k = 0; k < n; ++k) {
      hal::CanFrame f;
      f.id = (std::uint32_t{base} << 4) | static_cast<std::uint32_t>(uni(0, 15));
      f.dlc = static_cast<std::uint8_t>(uni(0, 8));
      for (auto& b : f.data) b = static_cast<std::uint8_t>(uni(0, 255));
      (void)junk_can_->send(f);
    }
  }

  // ---- one cycle -----------------------------------------------------------------------------
  void one_cycle() {
    schedule_faults();
    if (!cell_ && cycle_ >= reboot_at_) power_on();
    if (cell_) plc();
    if (robot_restart_at_ != 0 && cycle_ >= robot_restart_at_) start_robot(false);
    robot_send();
    for (int s = 0; s < o_.substeps; ++s) substep(s);
    if (robot_) robot_->end_cycle();
    if (robot_ && !robot_->running() && robot_restart_at_ == 0) {
      ++robot_stops_[static_cast<int>(robot_->stop_reason())];
      robot_restart_at_ = cycle_ + uni(5, 60);  // the robot program starts RSI again
    }
    ++occupancy_[cell_ ? static_cast<int>(state()) : 5];
    if (cell_) {  // the learned feedforward (--pass-learning): passes counted, and forgotten
      const std::uint16_t held = cell_->loop_state().learn.passes;
      if (held > learnt_held_) ++learnt_passes_;
      if (held < learnt_held_) ++learnt_forgotten_;
      learnt_most_ = std::max(learnt_most_, held);
      learnt_held_ = held;
    }
  }

  void substep(int s) {
    clock_.advance_ns(substep_ns_);
    ++pass_;
    const std::uint64_t now = clock_.now_ns();
    // The sensor: requests in, due answers out. What it sent decides the sensor truth.
    const std::uint32_t sg0 = sensor_->stats().sg_answers;
    const auto& ef0 = sensor_->faults();
    const bool broken = ef0.wrong_dlc != 0 || ef0.swap_frames != 0 || ef0.drop_frame2 != 0;
    sensor_->pump(*sensor_can_, now);
    const bool port_ok = cell_can_->status().state != hal::CanBusState::BusOff;
    if (sensor_->stats().sg_answers != sg0 && port_ok) {
      const auto& ef = sensor_->faults();
      const bool dirty = ef.saturate_gage >= 0 || ef.status_bits != 0;
      if (dirty) dirty_answers_ += sensor_->stats().sg_answers - sg0;
      else if (!broken) last_clean_ns_ = now;  // junk frames beside it do not make it unclean
    }
    if (garbage_until_ != 0 && chance(0.3)) junk(static_cast<int>(uni(1, 3)));
    if (flood_ && s == 0) {
      junk(300);  // more than the cell's receive queue holds
      flood_ = false;
    }
    // The network: at most one datagram per pass (so every reply belongs to one packet).
    const WireItem* sent = nullptr;
    WireItem item;
    if (!wire_.empty()) {
      auto it = std::min_element(wire_.begin(), wire_.end(),
                                 [](const WireItem& a, const WireItem& b) { return a.due != b.due ? a.due < b.due : a.order < b.order; });
      if (it->due <= pass_) {
        item = *it;
        wire_.erase(it);
        (void)net_->inject(item.from, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(item.bytes.data()), item.bytes.size()), kCell);
        sent = &item;
      }
    }
    bool plc_command_now = plc_sent_this_cycle_ && s == 0;
    if (cell_) {
      const app::CellConfig cfg = cell_->config();
      const bool corr_before = correcting();
      const std::uint32_t sessions_before = cell_->link().session().n.sessions;
      const std::uint32_t packets_before = cell_->counters().packets;
      cell_->poll();
      // The state a fault latched in this pass came from: the one the pass's step ended in, when the
      // fault came after it (the driver, the CAN watch, the RSI gap watch: e.g. a retract that
      // cleared to IDLE in the step, then a bus-off), else the one before the pass.
      latch_from_ = prev_state_;
      stepped_ = cell_->counters().packets != packets_before;
      if (stepped_ && cell_->last_output().state != CellState::Fault)
        latch_from_ = cell_->last_output().state;
      if (sdo_ && !sdo_->judged_state && sdo_->sent_pass + 1 == pass_) {
        sdo_->correcting_before = corr_before;
        sdo_->correcting_after = correcting();
        sdo_->judged_state = true;
      }
      const std::uint32_t sessions_after = cell_->link().session().n.sessions;
      if (sessions_after > sessions_before && sessions_after >= 2) totals_ = {};  // app::restart_session
      check_replies(sent, cfg, now);
      watch_faults(now, plc_command_now);
    } else {
      drain_replies();
      hal::CanFrame f;
      while (cell_can_->receive(f) == hal::IoResult::Ok) {
      }
    }
    plc_receive(now);
    if (cell_) check_emcy_bound(now);
  }

  // ---- replies: limits, fresh force, answered ------------------------------------------------
  void drain_replies() {
    std::array<std::uint8_t, 2048> buf{};
    hal::Endpoint from{};
    for (std::size_t i = 0; i < kRobotPorts.size(); ++i)
      while (robot_udp_[i]->receive(std::span<std::uint8_t>(buf), from) != 0) {
      }
  }

  void check_replies(const WireItem* sent, const app::CellConfig& cfg, std::uint64_t now) {
    std::array<std::uint8_t, 2048> buf{};
    int answers = 0;
    for (std::size_t i = 0; i < kRobotPorts.size(); ++i) {
      hal::Endpoint from{};
      std::int32_t n;
      while ((n = robot_udp_[i]->receive(std::span<std::uint8_t>(buf), from)) != 0) {
        if (n < 0) continue;
        const std::string_view text(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n));
        ++answers;
        ++replies_;
        if (sent == nullptr || sent->from.port != kRobotPorts[i] || sent->from.ipv4 != kRobotIp)
          violate(kAnswered, "a reply to port %u that answers no packet of this pass", kRobotPorts[i]);
        const auto sen = emu::read_sen(text);
        if (!sen) {
          violate(kLimits, "a reply the robot cannot read: %.*s", static_cast<int>(std::min<std::size_t>(text.size(), 200)), text.data());
          continue;
        }
        if (sent != nullptr && sent->expect != WireItem::Either && sen->ipoc != sent->ipoc)
          violate(kAnswered, "reply echoes IPOC %s, the packet had %s", sen->ipoc.c_str(), sent->ipoc.c_str());
        check_correction(*sen, cfg, now);
        if (robot_ && i == robot_port_) (void)robot_->on_reply(text);
      }
    }
    if (sent == nullptr) return;
    const rsi::LinkConfig& l = cfg.rsi;
    const bool from_robot = l.robot.ipv4 != 0 && sent->from.ipv4 == l.robot.ipv4 && (l.robot.port == 0 || sent->from.port == l.robot.port);
    if (sent->expect == WireItem::Answer && from_robot) {
      ++good_packets_;
      if (answers != 1) violate(kAnswered, "a well-formed packet (IPOC %s) got %d replies in its pass", sent->ipoc.c_str(), answers);
    } else if (sent->expect == WireItem::Answer) {
      ++wrong_peer_packets_;  // the configured robot is another address (after a restore): never answered
      if (answers != 0) violate(kAnswered, "a packet from an address that is not the configured robot was answered");
    } else if (sent->expect == WireItem::NoAnswer) {
      ++bad_packets_;
      if (answers != 0) violate(kAnswered, "a malformed or foreign packet was answered");
    } else if (answers > 1) {
      violate(kAnswered, "a fuzzed packet got %d replies", answers);
    }
  }

  void check_correction(const emu::SenReplyText& sen, const app::CellConfig& cfg, std::uint64_t now) {
    const std::array<double, 6> rk = sen.rkorr.value_or(std::array<double, 6>{});
    const std::int32_t step_mm = rsi::to_wire_units(fx::abs(cfg.max_step_mm)), step_deg = rsi::to_wire_units(fx::abs(cfg.max_step_deg));
    const std::int32_t tot_mm = rsi::to_wire_units(fx::abs(cfg.max_total_mm)), tot_deg = rsi::to_wire_units(fx::abs(cfg.max_total_deg));
    for (std::size_t a = 0; a < 6; ++a) {
      const auto u = static_cast<std::int64_t>(std::llround(rk[a] * 1e4));
      const std::int64_t step = a < 3 ? step_mm : step_deg, tot = a < 3 ? tot_mm : tot_deg;
      totals_[a] += u;
      if (u > step || u < -step) violate(kLimits, "RKorr axis %zu = %.4f beyond max_step %.4f", a, rk[a], static_cast<double>(step) * 1e-4);
      if (totals_[a] > tot || totals_[a] < -tot)
        violate(kLimits, "total correction axis %zu = %.4f beyond max_total %.4f", a, static_cast<double>(totals_[a]) * 1e-4,
                static_cast<double>(tot) * 1e-4);
      max_abs_step_ = std::max<std::int64_t>(max_abs_step_, u < 0 ? -u : u);
      max_abs_total_ = std::max<std::int64_t>(max_abs_total_, totals_[a] < 0 ? -totals_[a] : totals_[a]);
    }
    // Toward the belt: the belt frame is the base (belt_abc 0), press_direction -1 along Z: -Z.
    const bool pressing = std::llround(rk[2] * 1e4) < 0;
    if (!pressing) return;
    ++press_replies_;
    const std::uint64_t timeout_ns = std::uint64_t{cfg.sensor_timeout_us} * 1000u;
    if (!cell_->has_sample()) violate(kFreshForce, "pressing (Z %.4f) with no sample ever taken", rk[2]);
    else if (now - cell_->newest_sample().t_ns > timeout_ns)
      violate(kFreshForce, "pressing (Z %.4f) with a sample %.1f ms old", rk[2], static_cast<double>(now - cell_->newest_sample().t_ns) * 1e-6);
    // The state of the step that made this reply (a fault latched later in the same pass counts from the next one).
    if (cell_->last_output().state == CellState::Fault)
      violate(kFreshForce, "pressing (Z %.4f) in FAULT (%s)", rk[2], fault_name(cell_->faults().latched()));
    // The emulator's side, with one cycle for the answer's way to the cell (it is counted when queued).
    if (now - last_clean_ns_ > timeout_ns + kCycleNs)
      violate(kFreshForce, "pressing (Z %.4f) though the sensor sent no clean sample for %.1f ms", rk[2],
              static_cast<double>(now - last_clean_ns_) * 1e-6);
    if ((saturate_until_ != 0 || critical_until_ != 0) && dirty_answers_ >= 5)
      violate(kFreshForce, "pressing (Z %.4f) while the sensor reports saturation / critical status (%u samples)", rk[2], dirty_answers_);
  }

  // ---- faults: reaction and EMCY -------------------------------------------------------------
  void watch_faults(std::uint64_t now, bool command_this_pass) {
    const Fault lat = cell_->faults().latched();
    const CellState st = state();
    if (lat != Fault::None && lat != prev_latched_) {
      ++latches_;
      ++latched_in_[static_cast<int>(latch_from_)];
      const Reaction want = expected_reaction(lat, latch_from_);
      const Reaction seen = st != CellState::Fault ? Reaction::Count : (retracting() ? Reaction::Retract : Reaction::Hold);
      ++reactions_[{lat, seen}];
      // A command handled in this pass may have moved the state before the fault came (e.g. IDLE
      // -> APPROACH): then the reaction of either state is right.
      bool ok = seen == want;
      for (CellState alt : {CellState::Idle, CellState::Approach, CellState::Retract})
        ok = ok || (command_this_pass && seen == expected_reaction(lat, alt));
      if (!ok)
        violate(kFaultReport, "%u %s latched after %s: reaction %s (%s), want %s [before the pass %s, step: %s, fault %u, stepped %d]",
                static_cast<unsigned>(lat), fault_name(lat), app::to_string(latch_from_), reaction_name(seen), app::to_string(st),
                reaction_name(want), app::to_string(prev_state_), app::to_string(cell_->last_output().state),
                static_cast<unsigned>(cell_->last_output().fault), stepped_ ? 1 : 0);
      if (cell_->node().nmt_state() == canopen::NmtState::PreOperational || cell_->node().nmt_state() == canopen::NmtState::Operational)
        pending_emcy_.push_back({lat, now});
    }
    prev_latched_ = lat;
    prev_state_ = st;
  }

  // The bound runs while the node can send: an EMCY cannot leave a bus-off controller, so for a
  // fault latched during a bus-off (CanBusOff itself) it counts from the recovery.
  void check_emcy_bound(std::uint64_t now) {
    if (cell_can_->status().state == hal::CanBusState::BusOff)
      for (auto& p : pending_emcy_) p.t_ns = now;
    for (auto it = pending_emcy_.begin(); it != pending_emcy_.end();) {
      if (now - it->t_ns > kEmcyBoundNs) {
        violate(kFaultReport, "no EMCY for latched fault %u %s within %.0f ms", static_cast<unsigned>(it->f), fault_name(it->f),
                static_cast<double>(kEmcyBoundNs) * 1e-6);
        it = pending_emcy_.erase(it);
      } else {
        ++it;
      }
    }
  }

  // ---- the PLC -------------------------------------------------------------------------------
  struct Sdo {
    enum What : std::uint8_t { Command, Unlock, WriteLive, WriteNotLive, WriteInvalid, Store, Restore, Commission } what = Command;
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    std::int64_t value = 0;
    std::uint32_t size = 4;
    bool cut = false;     // Store/Restore: the power goes in this save
    bool reboot = false;  // Store: a power cut right after the save
    // filled when sent
    std::uint64_t sent_pass = 0, sent_cycle = 0;
    bool judged_state = false, correcting_before = false, correcting_after = false;
    std::vector<std::uint8_t> set_before;
    std::uint32_t boots = 0;
  };
  struct PlcAction {
    bool nmt = false;
    std::uint8_t nmt_cmd = 0;
    Sdo sdo;
  };

  static PlcAction sdo_action(Sdo::What w, std::uint16_t index, std::uint8_t sub, std::int64_t value, std::uint32_t size) {
    PlcAction a;
    a.sdo.what = w;
    a.sdo.index = index;
    a.sdo.sub = sub;
    a.sdo.value = value;
    a.sdo.size = size;
    return a;
  }
  static PlcAction nmt_action(std::uint8_t cmd) {
    PlcAction a;
    a.nmt = true;
    a.nmt_cmd = cmd;
    return a;
  }
  void queue_unlock() { plc_queue_.push_back(sdo_action(Sdo::Unlock, 0x2000, 0, params::kUnlockSignature, 4)); }
  void queue_command(std::uint16_t index, std::int64_t v) { plc_queue_.push_back(sdo_action(Sdo::Command, index, 0, v, 1)); }

  void queue_write(Sdo::What kind) {
    queue_unlock();
    const auto q = [](double v) { return static_cast<std::int64_t>(q16::from_double(v).raw()); };
    PlcAction a;
    if (kind == Sdo::WriteLive) {
      inject(kWriteLive);
      switch (uni(0, 3)) {
        case 0: a = sdo_action(kind, 0x2200, 0, q(unid(8.0, 22.0)), 4); break;   // f_ref
        case 1: a = sdo_action(kind, 0x2201, 0, q(unid(10.0, 40.0)), 4); break;  // ramp
        case 2: a = sdo_action(kind, 0x1017, 0, static_cast<std::int64_t>(uni(200, 1000)), 2); break;
        default: a = sdo_action(kind, 0x1801, 5, static_cast<std::int64_t>(uni(20, 200)), 2); break;
      }
    } else if (kind == Sdo::WriteNotLive) {
      inject(kWriteNotLive);
      switch (uni(0, 3)) {
        case 0: a = sdo_action(kind, 0x2204, 0, q(unid(1.5, 3.0)), 4); break;   // contact threshold
        case 1: a = sdo_action(kind, 0x2205, 0, q(unid(3.0, 8.0)), 4); break;   // approach speed
        case 2: a = sdo_action(kind, 0x2206, 0, q(unid(8.0, 15.0)), 4); break;  // retract speed
        default: a = sdo_action(kind, 0x2218, 0, static_cast<std::int64_t>(uni(8, 15)), 2); break;  // late limit
      }
    } else {
      inject(kWriteInvalid);
      switch (uni(0, 5)) {
        case 0: a = sdo_action(kind, 0x2204, 0, q(2000.0), 4); break;  // above the row's maximum
        case 1: a = sdo_action(kind, 0x2216, 0, 0, 4); break;          // below the row's minimum
        case 2: a = sdo_action(kind, 0x2200, 0, q(500.0), 4); break;   // outside the working range
        case 3: a = sdo_action(kind, 0x2211, 0, q(10.0), 4); break;    // max_step above max_total
        case 4: a = sdo_action(kind, 0x2200, 0, q(15.0), 2); break;    // wrong length
        default: a = sdo_action(kind, 0x2217, 0, 0, 2); break;         // rsi_missing_limit_cycles 0
      }
    }
    plc_queue_.push_back(a);
  }

  void queue_store(bool cut, bool restore) {
    queue_unlock();
    PlcAction a = sdo_action(restore ? Sdo::Restore : Sdo::Store, restore ? 0x1011 : 0x1010, 1,
                             restore ? params::kLoadSignature : params::kSaveSignature, 4);
    a.sdo.cut = cut;
    a.sdo.reboot = !cut && chance(0.5);
    plc_queue_.push_back(a);
    if (restore && !cut) plc_queue_.push_back(nmt_action(0x81));  // the restored set takes effect at reset node
  }

  void queue_commission() {
    queue_unlock();
    plc_queue_.push_back(sdo_action(Sdo::Commission, 0x2500, 0, kRobotIp, 4));
    plc_queue_.push_back(sdo_action(Sdo::Commission, 0x2501, 0, 0, 2));
    queue_store(false, false);
    plc_queue_.back().sdo.reboot = false;
  }

  void send_sdo(Sdo s) {
    hal::CanFrame f;
    f.id = 0x600u + cell_->node().node_id();
    f.dlc = 8;
    f.data[0] = static_cast<std::uint8_t>(0x23u | ((4u - s.size) << 2));
    f.data[1] = static_cast<std::uint8_t>(s.index);
    f.data[2] = static_cast<std::uint8_t>(s.index >> 8);
    f.data[3] = s.sub;
    for (std::uint32_t i = 0; i < s.size; ++i) f.data[4 + i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(s.value) >> (8 * i));
    if ((s.what == Sdo::Store || s.what == Sdo::Restore) && s.cut && !cut_armed_) {
      store_.cut_power_in_next_save(uni(0, params::kMaxRecord));
      cut_armed_ = true;
    }
    if (s.what == Sdo::Store || s.what == Sdo::Restore) {
      // The candidates of a power cut in this save: what the store holds, and what is being stored.
      params::ParamSet old;
      (void)params::decode_record(store_.stored(), old);
      stored_before_ = record_of(old);
      being_stored_ = s.what == Sdo::Store ? record_of(cell_->node().params()) : record_of(params::default_param_set());
    }
    s.sent_pass = pass_;
    s.sent_cycle = cycle_;
    s.set_before = record_of(cell_->node().params());
    s.boots = boots_;
    (void)plc_can_->send(f);
    sdo_ = std::move(s);
    plc_sent_this_cycle_ = true;
  }

  void plc() {
    plc_sent_this_cycle_ = false;
    if (sdo_ && cycle_ - sdo_->sent_cycle > 25) {  // unanswered (bus-off, a reset): given up
      ++sdo_timeouts_;
      if ((sdo_->what == Sdo::Store || sdo_->what == Sdo::Restore) && cut_armed_) cut_pending_unknown_ = true;
      sdo_.reset();
      plc_queue_.clear();  // the rest of that sequence (an unlock lost in a bus-off: the store would be locked)
    }
    if (sdo_) return;
    if (!plc_queue_.empty()) {
      PlcAction a = std::move(plc_queue_.front());
      plc_queue_.pop_front();
      if (a.nmt) {
        hal::CanFrame f;
        f.id = 0x000;
        f.dlc = 2;
        f.data[0] = a.nmt_cmd;
        f.data[1] = cell_->node().node_id();
        (void)plc_can_->send(f);
        plc_sent_this_cycle_ = true;
        if (a.nmt_cmd == 0x81) inject(kNmtReset);
      } else {
        send_sdo(std::move(a.sdo));
      }
      return;
    }
    if (need_nmt_start_) {
      need_nmt_start_ = false;
      if (chance(0.8)) plc_queue_.push_back(nmt_action(0x01));  // operational (else: stays pre-operational)
      return;
    }
    if (cell_->config().rsi.robot.ipv4 != kRobotIp) {  // after a restore: commission the robot's address again
      queue_commission();
      return;
    }
    const CellState st = state();
    switch (st) {
      case CellState::Idle: {
        force_until_ = 0;
        fault_dwell_until_ = 0;
        if (idle_until_ == 0) idle_until_ = cycle_ + uni(0, 120);
        if (chance(0.01)) queue_write(Sdo::WriteNotLive);
        else if (chance(0.005)) queue_write(Sdo::WriteInvalid);
        else if (chance(0.005)) queue_write(Sdo::WriteLive);
        else if (chance(0.0025)) {
          // Every fourth is a restore (0x1011): a short soak sees one, not only when the dice allow it.
          if (++idle_stores_ % 4 == 0) {
            inject(kRestore);
            queue_store(chance(0.3), true);
          } else {
            const bool cut = chance(0.5);
            inject(cut ? kStoreCut : kStore);
            queue_store(cut, false);
          }
        }
        if (!plc_queue_.empty()) return;
        if (cycle_ < idle_until_) return;
        if (cell_->driver().state() != sensing::ati::AtiState::Running || !robot_ || !robot_->running()) return;
        if (!tared_ && true_force_ == 0.0) {
          tared_ = true;
          queue_command(0x2014, 1);  // tare, out of contact
        }
        queue_command(0x2010, 1);  // enable
        queue_command(0x2011, 1);  // approach
        idle_until_ = 0;
        return;
      }
      case CellState::Approach:
        if (chance(0.005)) queue_write(chance(0.5) ? Sdo::WriteNotLive : Sdo::WriteLive);
        return;
      case CellState::Force:
        if (force_until_ == 0) force_until_ = cycle_ + uni(50, 1500);
        if (cycle_ >= force_until_) {
          if (chance(0.8)) queue_command(0x2012, 1);  // retract
          else queue_command(0x2010, 0);              // disable: retracts too
          force_until_ = cycle_ + 10000000;
          return;
        }
        if (chance(0.004)) queue_write(Sdo::WriteLive);
        else if (chance(0.003)) queue_write(Sdo::WriteNotLive);
        else if (chance(0.002)) queue_write(Sdo::WriteInvalid);
        else if (chance(0.0005)) queue_store(false, false);  // refused while correcting
        return;
      case CellState::Retract:
        if (chance(0.003)) queue_write(Sdo::WriteNotLive);
        return;
      case CellState::Fault:
        if (retracting()) return;
        if (fault_dwell_until_ == 0) fault_dwell_until_ = cycle_ + uni(0, 80);
        if (chance(0.003)) queue_write(chance(0.5) ? Sdo::WriteNotLive : Sdo::WriteInvalid);
        if (!plc_queue_.empty() || cycle_ < fault_dwell_until_) return;
        if (chance(0.05)) {
          const bool cut = chance(0.5);
          inject(cut ? kStoreCut : kStore);
          queue_store(cut, false);
          return;
        }
        if (chance(0.2)) plc_queue_.push_back(nmt_action(0x81));  // NMT reset node first
        queue_command(0x2013, 1);  // reset
        fault_dwell_until_ = 0;
        return;
    }
  }

  void plc_receive(std::uint64_t now) {
    hal::CanFrame f;
    while (plc_can_->receive(f) == hal::IoResult::Ok) {
      if (!cell_) continue;
      const std::uint8_t node = cell_->node().node_id();
      if (f.id == 0x080u + node && f.dlc == 8) {
        const auto code = static_cast<Fault>(f.data[3] | (f.data[4] << 8));
        ++emcy_[code];
        for (auto it = pending_emcy_.begin(); it != pending_emcy_.end(); ++it)
          if (it->f == code) {
            emcy_latency_max_ns_ = std::max(emcy_latency_max_ns_, now - it->t_ns);
            pending_emcy_.erase(it);
            break;
          }
      } else if (f.id == 0x700u + node && f.dlc == 1 && f.data[0] == 0x00) {
        need_nmt_start_ = true;  // boot-up: the node is pre-operational again
      } else if (f.id == 0x580u + node && sdo_) {
        const std::uint32_t v = static_cast<std::uint32_t>(f.data[4]) | (static_cast<std::uint32_t>(f.data[5]) << 8) |
                                (static_cast<std::uint32_t>(f.data[6]) << 16) | (static_cast<std::uint32_t>(f.data[7]) << 24);
        const std::uint32_t abort = f.data[0] == 0x80 ? v : 0;
        Sdo s = std::move(*sdo_);
        sdo_.reset();
        judge_sdo(s, abort);
      }
    }
  }

  // The node's value of a row, as its bytes.
  std::vector<std::uint8_t> row_bytes(std::uint16_t index, std::uint8_t sub, std::uint32_t size) const {
    std::vector<std::uint8_t> b(size);
    (void)cell_->node().read(index, sub, std::span<std::uint8_t>(b));
    return b;
  }

  void judge_sdo(Sdo& s, std::uint32_t abort) {
    ++aborts_[abort];
    const bool same_boot = s.boots == boots_;
    const bool unambiguous = s.judged_state && s.correcting_before == s.correcting_after;
    const bool corr = s.correcting_before;
    const auto unchanged = [&] { return !same_boot || record_of(cell_->node().params()) == s.set_before; };
    const auto taken = [&] {
      std::vector<std::uint8_t> want(s.size);
      for (std::uint32_t i = 0; i < s.size; ++i) want[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(s.value) >> (8 * i));
      return row_bytes(s.index, s.sub, s.size) == want;
    };
    switch (s.what) {
      case Sdo::Command:
        ++commands_[abort == 0 ? 0 : 1];
        break;
      case Sdo::Unlock:
        if (abort != 0) violate(kParamWrite, "unlock refused: abort 0x%08X", abort);
        break;
      case Sdo::WriteLive:
      case Sdo::Commission:
        if (abort != 0) violate(kParamWrite, "valid write 0x%04X:%u refused: abort 0x%08X", s.index, s.sub, abort);
        else if (!taken()) violate(kParamWrite, "write 0x%04X:%u accepted but not in the set", s.index, s.sub);
        if (s.what == Sdo::WriteLive) ++writes_[abort == 0 ? 0 : 1];
        break;
      case Sdo::WriteNotLive:
        if (unambiguous && corr && abort != static_cast<std::uint32_t>(canopen::Abort::DeviceState))
          violate(kParamWrite, "not-live write 0x%04X while correcting: abort 0x%08X, want 0x08000022", s.index, abort);
        if (unambiguous && !corr && abort != 0) violate(kParamWrite, "not-live write 0x%04X in %s refused: 0x%08X", s.index, app::to_string(state()), abort);
        if (abort == 0 && !taken()) violate(kParamWrite, "write 0x%04X accepted but not in the set", s.index);
        if (abort != 0 && !unchanged()) violate(kParamWrite, "refused write 0x%04X changed the set", s.index);
        ++writes_[abort == 0 ? 2 : 3];
        break;
      case Sdo::WriteInvalid:
        if (abort == 0) violate(kParamWrite, "invalid write 0x%04X:%u value %" PRId64 " accepted", s.index, s.sub, s.value);
        else if (!unchanged()) violate(kParamWrite, "refused invalid write 0x%04X changed the set", s.index);
        ++writes_[abort == 0 ? 4 : 5];
        break;
      case Sdo::Store:
      case Sdo::Restore: {
        const bool cut = cut_armed_ || cut_pending_unknown_;
        if (abort == static_cast<std::uint32_t>(canopen::Abort::DeviceState)) {
          if (unambiguous && !corr) violate(kParamWrite, "store/restore refused with 0x08000022 while not correcting");
          ++store_results_[2];
          break;
        }
        if (unambiguous && corr) violate(kParamWrite, "store/restore while correcting answered 0x%08X, want 0x08000022", abort);
        if (cut) {
          cut_armed_ = false;
          cut_pending_unknown_ = false;
          if (abort == 0) violate(kPowerCutInv, "a save cut by a power loss was reported done");
          ++store_results_[1];
          power_cut({stored_before_, being_stored_});  // the power went during the save
          return;
        }
        if (abort != 0) violate(kParamWrite, "store/restore refused: abort 0x%08X", abort);
        ++store_results_[0];
        if (abort == 0 && s.reboot) power_cut({being_stored_});
        break;
      }
    }
  }

  // ---- the report ----------------------------------------------------------------------------
  int report(double wall, double cpu) {
    std::uint64_t total_viol = 0;
    for (auto v : viol_) total_viol += v;
    std::printf("\nbeltforce soak: seed %" PRIu64 ", %" PRIu64 " cycles of 4 ms, %d main-loop passes per cycle\n", o_.seed, o_.cycles, o_.substeps);
    std::printf("  simulated %.1f s (%.2f h); wall %.1f s, CPU %.1f s (%.2f us CPU per cycle); %u boots\n",
                static_cast<double>(clock_.now_ns()) * 1e-9, static_cast<double>(clock_.now_ns()) * 1e-9 / 3600.0, wall, cpu,
                cpu * 1e6 / static_cast<double>(o_.cycles), boots_);
    std::printf("  robot packets answered %" PRIu64 " (well-formed %" PRIu64 ", malformed/foreign unanswered %" PRIu64
                ", to an unconfigured robot %" PRIu64 "), pressing replies %" PRIu64 "\n",
                replies_, good_packets_, bad_packets_, wrong_peer_packets_, press_replies_);
    std::printf("  largest |RKorr| %.4f mm, largest |total| %.4f mm; EMCY latency max %.1f ms; SDO unanswered %" PRIu64
                "; power-cut checks %" PRIu64 "\n",
                static_cast<double>(max_abs_step_) * 1e-4, static_cast<double>(max_abs_total_) * 1e-4,
                static_cast<double>(emcy_latency_max_ns_) * 1e-6, sdo_timeouts_, power_checks_);
    std::printf("  robot RSI stops: sensor <Stop> %" PRIu64 ", timeout %" PRIu64 ", POSCORR %" PRIu64 ", power cut %" PRIu64 "\n",
                robot_stops_[static_cast<int>(emu::StopReason::StopRequested)], robot_stops_[static_cast<int>(emu::StopReason::Timeout)],
                robot_stops_[static_cast<int>(emu::StopReason::PosCorr)], robot_stops_[static_cast<int>(emu::StopReason::Completed)]);
    std::printf("\n  injected (kind: total | in IDLE APPROACH FORCE RETRACT FAULT OFF)\n");
    for (int k = 0; k < kKinds; ++k) {
      std::printf("    %-22s %7" PRIu64 " |", kKindNames[k], injected_[k]);
      for (int s = 0; s < 6; ++s) std::printf(" %6" PRIu64, injected_in_[k][s]);
      std::printf("\n");
    }
    std::printf("\n  learned feedforward: %s; passes learnt %" PRIu64 ", forgotten %" PRIu64 " times, most held at once %u\n",
                o_.pass_learning ? "on at start" : "off", learnt_passes_, learnt_forgotten_, static_cast<unsigned>(learnt_most_));
    std::printf("\n  state occupancy (cycles)\n");
    for (int s = 0; s < 6; ++s)
      std::printf("    %-16s %10" PRIu64 "  %5.1f %%   latches from it: %" PRIu64 "\n", kStateNames[s], occupancy_[s],
                  100.0 * static_cast<double>(occupancy_[s]) / static_cast<double>(o_.cycles), s < 5 ? latched_in_[s] : 0);
    std::printf("\n  latched faults and the reaction seen (code name: reaction count; EMCY frames with the code)\n");
    for (const auto& [k, n] : reactions_)
      std::printf("    %u %-24s %-8s %7" PRIu64 "   EMCY %" PRIu64 "\n", static_cast<unsigned>(k.first), fault_name(k.first),
                  reaction_name(k.second), n, emcy_[k.first]);
    std::printf("\n  counted faults (occurrences over all boots; EMCY frames)\n");
    for (const auto& i : kFaultTable)
      if (i.reaction == Reaction::Count && fault_counts_[i.code] != 0)
        std::printf("    %u %-24s %9" PRIu64 "   EMCY %" PRIu64 "\n", static_cast<unsigned>(i.code), i.name.data(), fault_counts_[i.code], emcy_[i.code]);
    std::printf("  the node's own: 403 store_write_failed EMCY %" PRIu64 "\n", emcy_[Fault::StoreWriteFailed]);
    std::printf("\n  SDO: live writes ok %" PRIu64 " refused %" PRIu64 "; not-live ok %" PRIu64 " refused %" PRIu64 "; invalid ok %" PRIu64
                " refused %" PRIu64 "; commands ok %" PRIu64 " refused %" PRIu64 "; stores ok %" PRIu64 " cut %" PRIu64 " refused %" PRIu64 "\n",
                writes_[0], writes_[1], writes_[2], writes_[3], writes_[4], writes_[5], commands_[0], commands_[1], store_results_[0],
                store_results_[1], store_results_[2]);
    std::printf("  SDO answers by abort code:");
    for (const auto& [a, n] : aborts_) std::printf(" 0x%08X:%" PRIu64, a, n);
    std::printf("\n\n  invariant violations\n");
    for (int i = 0; i < kInvs; ++i) std::printf("    %-46s %" PRIu64 "\n", kInvNames[i], viol_[i]);
    int rc = total_viol == 0 ? 0 : 1;
    if (o_.require_coverage) {
      std::vector<std::string> missing;
      for (int k = 0; k < kKinds; ++k)
        if (injected_[k] == 0) missing.push_back(std::string("injected ") + kKindNames[k]);
      const std::pair<Fault, Reaction> want[] = {
          {Fault::SensorTimeout, Reaction::Retract}, {Fault::SensorCriticalStatus, Reaction::Retract},
          {Fault::GageSaturated, Reaction::Retract}, {Fault::CanBusOff, Reaction::Retract},
          {Fault::RsiPacketsMissing, Reaction::Hold}, {Fault::RsiLate, Reaction::Hold},
          {Fault::RsiSessionRestarted, Reaction::Hold}};
      for (const auto& w : want)
        if (reactions_[w] == 0)
          missing.push_back(std::string("reaction ") + std::to_string(static_cast<unsigned>(w.first)) + " " + reaction_name(w.second));
      for (Fault f : {Fault::CanErrorPassive, Fault::CanRxOverflow, Fault::RsiMalformed, Fault::RsiWrongPeer, Fault::SensorBadFrame})
        if (fault_counts_[f] == 0) missing.push_back(std::string("counted ") + fault_name(f));
      if (emcy_[Fault::StoreWriteFailed] == 0) missing.push_back("EMCY 403 store_write_failed");  // the node's own fault
      if (aborts_[static_cast<std::uint32_t>(canopen::Abort::DeviceState)] == 0) missing.push_back("abort 0x08000022 (not live)");
      if (writes_[5] == 0) missing.push_back("an invalid write refused");
      if (power_checks_ == 0) missing.push_back("a power-cut check");
      for (int s = 0; s < 5; ++s)
        if (occupancy_[s] == 0 || (s != 4 && latched_in_[s] == 0)) missing.push_back(std::string("faults hitting ") + kStateNames[s]);
      for (const auto& m : missing) std::printf("  COVERAGE missing: %s\n", m.c_str());
      if (!missing.empty()) rc = 1;
    }
    std::printf("\n%s\n", rc == 0 ? "PASS" : "FAIL");
    return rc;
  }

  static constexpr std::array<double, 6> kStart{500.0, 0.0, 800.0, 0.0, 90.0, 0.0};

  Options o_;
  std::mt19937_64 rng_;
  std::uint64_t substep_ns_;
  hal::VirtualClock clock_;
  std::unique_ptr<hal::VirtualCanBus> bus_ = std::make_unique<hal::VirtualCanBus>();
  std::unique_ptr<hal::VirtualDatagramNet> net_ = std::make_unique<hal::VirtualDatagramNet>();
  hal::VirtualCanPort *cell_can_ = nullptr, *sensor_can_ = nullptr, *plc_can_ = nullptr, *junk_can_ = nullptr;
  hal::VirtualDatagramPort* cell_udp_ = nullptr;
  std::array<hal::VirtualDatagramPort*, kRobotPorts.size()> robot_udp_{};
  hal::VirtualParamStore store_;
  hal::VirtualWatchdog wd_{clock_};
  std::unique_ptr<emulators::AtiSensorEmulator> sensor_;
  std::unique_ptr<emu::RobotEmulator> robot_;
  std::size_t robot_port_ = 0;
  std::unique_ptr<Runtime> cell_;
  double true_force_ = 0;

  std::uint64_t cycle_ = 0, pass_ = 0;
  std::map<Fault, Reaction> spec_;

  // injections in force
  std::uint64_t silence_until_ = 0, garbage_until_ = 0, busoff_until_ = 0, passive_until_ = 0, saturate_until_ = 0,
                critical_until_ = 0, loss_until_ = 0, late_until_ = 0, reboot_at_ = 0, robot_restart_at_ = 0;
  bool late_next_cycle_ = false, flood_ = false;
  unsigned idle_stores_ = 0;  // store/restore requests made in IDLE
  std::vector<WireItem> wire_;
  std::optional<WireItem> held_;
  std::uint64_t wire_order_ = 0;

  // sensor truth
  std::uint64_t last_clean_ns_ = 0;
  std::uint32_t dirty_answers_ = 0;

  // cell observation
  std::array<std::int64_t, 6> totals_{};
  std::uint32_t link_sessions_ = 0;
  Fault prev_latched_ = Fault::None;
  CellState prev_state_ = CellState::Idle, latch_from_ = CellState::Idle;
  bool stepped_ = false;
  struct PendingEmcy {
    Fault f;
    std::uint64_t t_ns;
  };
  std::vector<PendingEmcy> pending_emcy_;

  // PLC
  std::deque<PlcAction> plc_queue_;
  std::optional<Sdo> sdo_;
  bool need_nmt_start_ = true, tared_ = false, plc_sent_this_cycle_ = false, cut_armed_ = false, cut_pending_unknown_ = false;
  std::uint64_t idle_until_ = 0, force_until_ = 0, fault_dwell_until_ = 0;
  std::vector<std::vector<std::uint8_t>> candidates_;
  std::vector<std::uint8_t> stored_before_, being_stored_;

  // figures
  std::array<std::uint64_t, kInvs> viol_{};
  int printed_ = 0;
  std::array<std::uint64_t, kKinds> injected_{};
  std::array<std::array<std::uint64_t, 6>, kKinds> injected_in_{};
  std::array<std::uint64_t, 6> occupancy_{};
  std::uint16_t learnt_held_ = 0, learnt_most_ = 0;
  std::uint64_t learnt_passes_ = 0, learnt_forgotten_ = 0;
  std::array<std::uint64_t, 5> latched_in_{};
  std::map<std::pair<Fault, Reaction>, std::uint64_t> reactions_;
  std::map<Fault, std::uint64_t> emcy_, fault_counts_;
  std::map<std::uint32_t, std::uint64_t> aborts_;
  std::array<std::uint64_t, 6> writes_{};
  std::array<std::uint64_t, 2> commands_{};
  std::array<std::uint64_t, 3> store_results_{};
  std::array<std::uint64_t, 5> robot_stops_{};
  std::uint64_t latches_ = 0, replies_ = 0, good_packets_ = 0, bad_packets_ = 0, wrong_peer_packets_ = 0, press_replies_ = 0;
  std::uint64_t sdo_timeouts_ = 0, power_checks_ = 0, emcy_latency_max_ns_ = 0;
  std::int64_t max_abs_step_ = 0, max_abs_total_ = 0;
  std::uint32_t boots_ = 0;
};

bool parse_u64(const char* s, std::uint64_t& out) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(s, &end, 10);
  if (end == s || *end != '\0') return false;
  out = v;
  return true;
}

void usage() {
  std::printf(
      "usage: soak [--cycles N] [--seed S] [--substeps K] [--require-coverage] [--max-print N] [--progress N] [--spec PATH]\n"
      "            [--pass-learning]\n"
      "  --cycles N          4 ms RSI cycles to run (default 30000)\n"
      "  --seed S            the random seed (default 1); a run is a function of (seed, cycles, substeps)\n"
      "  --substeps K        main-loop passes per cycle, 4..40 (default 8: one every 0.5 ms)\n"
      "  --require-coverage  fail unless every fault kind was injected and every expected reaction seen\n"
      "  --max-print N       violations printed in full (default 10)\n"
      "  --progress N        a line every N cycles\n"
      "  --spec PATH         docs/fault-sequence.md (its first table gives the expected reactions)\n"
      "  --pass-learning     start with control.pass_learning on (the learned feedforward, until a restore)\n");
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    std::uint64_t v = 0;
    const bool has = i + 1 < argc;
    if (a == "--cycles" && has && parse_u64(argv[i + 1], v)) o.cycles = v, ++i;
    else if (a == "--seed" && has && parse_u64(argv[i + 1], v)) o.seed = v, ++i;
    else if (a == "--substeps" && has && parse_u64(argv[i + 1], v) && v >= 4 && v <= 40) o.substeps = static_cast<int>(v), ++i;
    else if (a == "--max-print" && has && parse_u64(argv[i + 1], v)) o.max_print = static_cast<int>(v), ++i;
    else if (a == "--progress" && has && parse_u64(argv[i + 1], v)) o.progress = v, ++i;
    else if (a == "--spec" && has) o.spec = argv[++i];
    else if (a == "--require-coverage") o.require_coverage = true;
    else if (a == "--pass-learning") o.pass_learning = true;
    else {
      usage();
      return a == "--help" || a == "-h" ? 0 : 2;
    }
  }
  Soak soak(o);
  return soak.run();
}
