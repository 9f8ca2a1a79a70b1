// The CANopen node of the coprocessor (CiA 301 subset, docs/canopen.md): NMT slave, heartbeat
// producer and consumer, SDO server over the parameter table, EMCY + fault history (0x1003), two
// telemetry TPDOs (event-timer or SYNC driven), RPDO1 into the live parameters (pdo_map.hpp),
// SYNC consumer, store/restore (0x1010/0x1011) over a hal::ParamStore. Allocation-free; templated on the
// CAN port, the store and the cell link (no virtual calls).
//
// Frame routing is the caller's: the CAN port is shared with the force sensor driver, so the
// board's receive loop offers each frame to handle_frame() (true = it was ours) and calls tick()
// every cycle for timers. filters() gives the acceptance filters this node needs.
//
// Write protection (accidental reconfiguration from another node): parameter writes, store and
// restore are accepted only in NMT pre-operational, or after writing the unlock signature to
// 0x2000 (valid until an NMT state change, a reset, or 60 s without a successful write).
// Refused: abort 0x08000020. Not-live parameters while the cell is correcting: abort 0x08000022.
// Commands (0x2010-0x2015) need no unlock: the cell's state machine decides (refused: 0x08000022).
//
// LSS (CiA 305, lss_slave.hpp) is served in every NMT state. A node ID configured by LSS is the
// 0x2F00 value (one pending ID, one path): it takes effect at NMT reset communication, or at
// once when the node had none. Node ID 0xFF = no ID: the node stays in NMT Initialising and
// answers nothing but LSS (no boot-up, heartbeat, SDO, EMCY, PDO) until a master gives it one.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/canopen/lss_slave.hpp"
#include "firmware/canopen/nmt.hpp"
#include "firmware/canopen/object_dictionary.hpp"
#include "firmware/canopen/sdo_server.hpp"
#include "firmware/params/cell_link.hpp"
#include "firmware/params/param_access.hpp"
#include "firmware/params/param_record.hpp"
#include "firmware/params/param_rules.hpp"
#include "firmware/params/param_table.hpp"
#include "firmware/params/pdo_map.hpp"
#include "hal/can.hpp"
#include "hal/param_store.hpp"

namespace bf::params {

inline constexpr std::uint32_t kEmcyBase = 0x080;
inline constexpr std::uint32_t kTpdo1Base = 0x180;
inline constexpr std::uint32_t kTpdo2Base = 0x280;
inline constexpr std::uint64_t kUnlockTimeoutNs = 60'000'000'000ull;
inline constexpr std::size_t kHistory = 8;

// CiA 301 emergency error code class of a fault (bits 0-15 of a 0x1003 entry and of EMCY).
constexpr std::uint16_t emcy_code(Fault f) {
  const auto n = static_cast<std::uint16_t>(f);
  if (n == 0) return 0x0000;
  if (n < 200) return 0x5000;  // device hardware: the force sensor
  if (n < 400) return 0xFF00;  // device specific: RSI link, force control
  if (n < 500) return 0x6300;  // software: data set
  switch (f) {
    case Fault::CanBusOff: return 0x8140;
    case Fault::CanErrorPassive: return 0x8120;
    case Fault::CanRxOverflow: return 0x8110;
    case Fault::PlcHeartbeatLost: return 0x8130;  // CiA 301: life guard or heartbeat error
    default: return 0x6100;  // internal software: loop overrun, watchdog
  }
}

// Error register bits for a fault (0x1001): bit 0 generic, bit 4 communication, bit 7 manufacturer.
constexpr std::uint8_t error_register_bits(Fault f) {
  const auto n = static_cast<std::uint16_t>(f);
  if (n == 0) return 0;
  const bool comm = (n >= 200 && n < 300) || f == Fault::CanBusOff || f == Fault::CanErrorPassive || f == Fault::CanRxOverflow;
  return static_cast<std::uint8_t>(0x01u | (comm ? 0x10u : 0x80u));
}

// A device row's constant value from its EDS default ("0x..", decimal, "$NODEID+0x..").
constexpr std::int64_t eval_default(std::string_view s, std::uint8_t node) {
  std::int64_t base = 0;
  if (s.substr(0, 8) == "$NODEID+") {
    base = node;
    s.remove_prefix(8);
  }
  std::int64_t v = 0;
  if (s.substr(0, 2) == "0x" || s.substr(0, 2) == "0X") {
    for (char c : s.substr(2)) v = v * 16 + (c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10);
  } else {
    for (char c : s) v = v * 10 + (c - '0');
  }
  return base + v;
}

template <hal::CanPort Port, hal::ParamStore Store, CellLink Cell>
class ParamNode {
 public:
  ParamNode(Port& port, Store& store, Cell& cell) : port_(port), store_(store), cell_(cell) {}

  // Power-on / NMT reset node: loads the stored set (defaults and StoreCorrupt when it is
  // unreadable or invalid; plain defaults when the store is empty), then resets communication.
  void boot(std::uint64_t now_ns) {
    const std::int32_t n = store_.load(std::span<std::uint8_t>(record_));
    if (n > 0) {
      last_load_ = decode_record(std::span<const std::uint8_t>(record_.data(), static_cast<std::size_t>(n)), active_);
    } else {
      active_ = default_param_set();
      active_.canopen.node_id = first_node_id_;  // a box fresh from the factory: the board's choice
      last_load_ = LoadResult{};
      last_load_.status = n == 0 ? RecordStatus::Empty : RecordStatus::Truncated;
    }
    store_corrupt_ = n < 0 || (last_load_.status != RecordStatus::Ok && last_load_.status != RecordStatus::Empty);
    seq_ = last_load_.seq;
    ++generation_;
    lss_.reset();  // power-on / reset node: LSS waiting, fast scan from the vendor ID
    reset_communication(now_ns);
    // Recorded now, announced by EMCY right after the boot-up message (tick()).
    if (store_corrupt_) record_fault(Fault::StoreCorrupt);
    boot_emcy_ = store_corrupt_;
  }

  // Offers one received frame; true when it was addressed to this node (NMT or SDO request).
  bool handle_frame(const hal::CanFrame& f, std::uint64_t now_ns) {
    now_ns_ = now_ns;
    if (f.extended) return false;
    if (f.id == canopen::kLssMasterCobId) {
      hal::CanFrame tx;
      if (lss_.handle(f, *this, tx)) send(tx);
      return true;
    }
    if (!has_node_id()) return f.id == canopen::kNmtCobId;  // LSS only: NMT, SDO and heartbeats ignored
    if (f.id == canopen::kNmtCobId) {
      const canopen::NmtEvent ev = nmt_.handle(f);
      if (ev == canopen::NmtEvent::StateChanged) {
        unlocked_ = false;
        next_tpdo1_ = next_tpdo2_ = now_ns;  // entering operational: first telemetry right away
      }
      if (ev == canopen::NmtEvent::ResetNode) request_reset(true);
      if (ev == canopen::NmtEvent::ResetCommunication) request_reset(false);
      return true;
    }
    if (consumed_cob() != 0 && f.id == consumed_cob() && !f.rtr && f.dlc == 1) {  // the PLC's heartbeat
      last_hb_ns_ = now_ns;
      hb_seen_ = true;
      hb_lost_ = false;
      return true;
    }
    if (f.id == (active_.canopen.sync_cob_id & 0x7FFu) && !f.rtr) {
      on_sync();
      return true;
    }
    if (const std::uint32_t cob = rpdo_cob(active_.canopen, node_); cob != 0 && f.id == cob && !f.rtr) {
      on_rpdo(f);
      return true;
    }
    if (f.id == sdo_.rx_cob_id()) {
      if (nmt_.state() == canopen::NmtState::Stopped) return true;  // no SDO while stopped
      hal::CanFrame tx;
      if (sdo_.handle(f, *this, now_ns, tx)) {
        send(tx);
        while (sdo_.pending(tx)) send(tx);  // the rest of a block upload sub-block
      }
      return true;
    }
    return false;
  }

  // Timers: SDO timeout, deferred resets, heartbeat, TPDOs, EMCY for new faults.
  void tick(std::uint64_t now_ns) {
    now_ns_ = now_ns;
    const CellStatus st = cell_.status();
    if (pending_reset_ != Reset::None && !st.correcting) {
      const bool node = pending_reset_ == Reset::Node;
      pending_reset_ = Reset::None;
      if (node) boot(now_ns);
      else reset_communication(now_ns);
    }
    hal::CanFrame tx;
    if (sdo_.poll(now_ns, tx)) send(tx);
    supervise_heartbeat(now_ns);
    flush_emcy();
    watch_faults(st);
    if (has_node_id() && nmt_.poll_heartbeat(now_ns, active_.canopen.heartbeat_ms, tx)) send(tx);
    if (boot_emcy_) {
      boot_emcy_ = false;
      emcy(Fault::StoreCorrupt);
    }
    if (nmt_.state() == canopen::NmtState::Operational) {
      const CanopenConfig& c = active_.canopen;
      if (!pdo_synchronous(c.tpdo1_type) && due(next_tpdo1_, c.tpdo1_period_ms, now_ns)) send(tpdo1(st));
      if (!pdo_synchronous(c.tpdo2_type) && due(next_tpdo2_, c.tpdo2_period_ms, now_ns)) send(tpdo2(st));
    }
  }

  // Convenience for a node that owns its port: drains it (bounded), then tick().
  void poll(std::uint64_t now_ns) {
    hal::CanFrame f;
    for (int k = 0; k < 32 && port_.receive(f) == hal::IoResult::Ok; ++k) handle_frame(f, now_ns);
    tick(now_ns);
  }

  // Acceptance filters for LSS requests (0x7E5, with or without a node ID), NMT, this node's SDO
  // requests, the consumed heartbeat, SYNC and RPDO1 (the SDO filter again in place of one not in
  // use). They change with the node ID, 0x1016, 0x1005 and 0x1400:01: the runtime compares and
  // sets them again.
  static constexpr std::size_t kFilters = 6;
  std::array<hal::CanFilter, kFilters> filters() const {
    const std::uint32_t hb = consumed_cob(), rpdo = rpdo_cob(active_.canopen, node_), sdo = sdo_.rx_cob_id();
    return {hal::CanFilter{canopen::kLssMasterCobId, 0x7FF}, hal::CanFilter{canopen::kNmtCobId, 0x7FF},
            hal::CanFilter{sdo, 0x7FF}, hal::CanFilter{hb != 0 ? hb : sdo, 0x7FF},
            hal::CanFilter{active_.canopen.sync_cob_id & 0x7FFu, 0x7FF}, hal::CanFilter{rpdo != 0 ? rpdo : sdo, 0x7FF}};
  }
  // CiA 301 error behaviour (0x1029:01) for a communication error the node or its board saw (the
  // runtime calls it when the CAN controller goes bus-off): only from operational.
  void on_communication_error() {
    if (nmt_.state() != canopen::NmtState::Operational) return;
    const std::uint8_t b = active_.canopen.comm_error_behaviour;
    if (b == 1) return;
    if (nmt_.enter(b == 2 ? canopen::NmtState::Stopped : canopen::NmtState::PreOperational)) {
      unlocked_ = false;
      ++comm_error_transitions_;
    }
  }
  std::uint32_t comm_error_transitions() const { return comm_error_transitions_; }

  // RPDO1 reception: frames taken, shorter than the mapping (dropped), with a value the
  // parameter rules refused (not applied). The runtime counts the last two as faults 507/508.
  std::uint32_t rpdo_received() const { return rpdo_rx_; }
  std::uint32_t rpdo_length_errors() const { return rpdo_short_; }
  std::uint32_t rpdo_refusals() const { return rpdo_refused_; }
  std::uint32_t syncs() const { return syncs_; }
  // 0x700 + the PLC's node ID when 0x1016:01 supervises one, else 0.
  std::uint32_t consumed_cob() const {
    const std::uint32_t hb = active_.canopen.heartbeat_consumer;
    return (hb & 0xFFFFu) != 0 ? canopen::kHeartbeatBase + ((hb >> 16) & 0x7Fu) : 0u;
  }
  // True once per loss of the PLC's heartbeat (then false until it came back and went again);
  // the runtime raises PlcHeartbeatLost when the cell corrects.
  bool take_heartbeat_lost() {
    const bool e = hb_event_;
    hb_event_ = false;
    return e;
  }
  std::uint32_t heartbeat_losses() const { return hb_losses_; }

  const ParamSet& params() const { return active_; }
  std::uint32_t generation() const { return generation_; }  // changes whenever params() changed
  bool store_corrupt() const { return store_corrupt_; }
  const LoadResult& last_load() const { return last_load_; }
  canopen::NmtState nmt_state() const { return nmt_.state(); }
  std::uint8_t node_id() const { return node_; }  // 0xFF: none (LSS only)
  bool has_node_id() const { return node_ != canopen::kNodeIdUnconfigured; }
  canopen::LssState lss_state() const { return lss_.state(); }
  // The board's identity hooks (before boot()): 0x1018:4, the ID a device identifies itself by
  // in LSS (the MCU's unique ID, beltforced's configuration or machine-id); the node ID used
  // while the store is empty (0xFF: none, a fresh box waits for LSS).
  void set_serial(std::uint32_t serial) { serial_ = serial; }
  void set_first_node_id(std::uint8_t id) { first_node_id_ = id; }
  std::uint8_t error_register() const {
    const CellStatus st = cell_.status();
    return static_cast<std::uint8_t>(error_register_bits(st.latched) |
                                     (store_corrupt_ ? error_register_bits(Fault::StoreCorrupt) : 0u));
  }
  Fault last_refusal() const { return last_refusal_; }
  // A board with the bootloader (firmware/boot) says so, with its image's body CRC (0x1F56).
  void set_program(std::uint32_t software_id, bool has_bootloader) {
    program_id_ = software_id;
    has_bootloader_ = has_bootloader;
  }
  // 0x1F51 = 0 or 2 was answered: the board restarts into its bootloader now.
  bool bootloader_requested() const { return bootloader_requested_; }
  std::uint32_t refused_writes() const { return refused_; }
  std::uint32_t store_failures() const { return store_failures_; }
  std::size_t emcy_waiting() const { return emcy_backlog_n_; }  // refused by the port, sent when it takes them
  std::uint32_t emcy_lost() const { return emcy_lost_; }        // refused while kHistory were waiting

  // ---- canopen::ObjectDictionary ----
  canopen::ObjectInfo info(std::uint16_t index, std::uint8_t sub) const {
    if (sub == 0 && implicit_sub0(index)) return {canopen::Abort::None, 1, true, false};
    const ParamDef* row = find_row(index, sub);
    if (row == nullptr) return {index_exists(index) ? canopen::Abort::NoSubIndex : canopen::Abort::NoObject};
    if (row->type == PType::Str && row->source == Source::Config)
      return {canopen::Abort::None, static_cast<std::uint32_t>(row->sget(active_).size()), true, row->access != Access::Ro,
              static_cast<std::uint32_t>(row->max)};
    const auto size = row->type == PType::Str ? static_cast<std::uint32_t>(row->device_default.size()) : type_size(row->type);
    return {canopen::Abort::None, size, row->access != Access::Wo, row->access != Access::Ro};
  }

  canopen::Abort read(std::uint16_t index, std::uint8_t sub, std::span<std::uint8_t> out) const {
    if (sub == 0 && implicit_sub0(index)) {
      out[0] = highest_sub(index);
      return canopen::Abort::None;
    }
    std::uint8_t e = 0;
    const ParamDef* row = find_row(index, sub, &e);
    if (row == nullptr) return canopen::Abort::NoObject;
    if (row->source == Source::Config) return read_config(active_, *row, e, out);
    if (row->type == PType::Str) {
      for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<std::uint8_t>(row->device_default[i]);
      return canopen::Abort::None;
    }
    encode_value(row->type, device_value(*row, e), out);
    return canopen::Abort::None;
  }

  canopen::Abort write(std::uint16_t index, std::uint8_t sub, std::span<const std::uint8_t> in) {
    std::uint8_t e = 0;
    const ParamDef* row = find_row(index, sub, &e);
    if (row == nullptr) return canopen::Abort::NoObject;
    if (row->access == Access::Ro) return canopen::Abort::ReadOnly;
    const CellStatus st = cell_.status();
    if (row->source == Source::Config) {
      if (!writes_allowed()) return refuse(canopen::Abort::CannotStore, Fault::ParameterLocked);
      if (st.correcting && !row->live) return refuse(canopen::Abort::DeviceState, Fault::ParameterLocked);
      if (in.size() == type_size(row->type))  // (a wrong size is write_config's abort)
        if (const canopen::Abort a = pdo_edit_rule(index, sub, decode_value(row->type, in)); a != canopen::Abort::None)
          return refuse(a, Fault::InvalidParameter);
      const WriteResult r = write_config(active_, scratch_, *row, e, in);
      if (r.abort != canopen::Abort::None) return refuse(r.abort, r.fault);
      ++generation_;
      unlock_deadline_ns_ = now_ns_ + kUnlockTimeoutNs;
      return canopen::Abort::None;
    }
    return device_write(*row, decode_value(row->type, in), st);
  }

  // ---- canopen::LssHost ----
  canopen::LssIdentity lss_identity() const {
    return {kVendorId, kProductCode, kRevision, serial_};
  }
  std::uint8_t lss_active_node_id() const { return node_; }
  std::uint8_t lss_pending_node_id() const { return active_.canopen.node_id; }
  // The pending ID is 0x2F00's: taken when the set stays valid with it (a sensor ID clash: no).
  bool lss_configure_node_id(std::uint8_t id) {
    scratch_ = active_;
    scratch_.canopen.node_id = id;
    if (validate(scratch_) != Fault::None) return false;
    active_.canopen.node_id = id;
    ++generation_;
    return true;
  }
  // No board sets its CAN bit rate from a parameter today (the STM32H7's FDCAN is configured for
  // the sensor's 1 Mbit/s, Linux's interface by systemd-networkd / ip link, the emulated bus has
  // no bit rate): every bit timing is "not supported" and activation is ignored (docs/canopen.md).
  bool lss_configure_bit_timing(std::uint8_t) { return false; }
  void lss_activate_bit_timing(std::uint16_t) {}
  // Store configuration: the pending node ID into the stored set, the rest as stored (a pending
  // parameter change made over SDO is not stored behind the user's back). 2 = storage failed.
  std::uint8_t lss_store() {
    if (cell_.status().correcting) return 2;
    if (!stored_set(scratch_)) {
      scratch_ = default_set_;
      scratch_.canopen.node_id = first_node_id_;
    }
    scratch_.canopen.node_id = active_.canopen.node_id;
    if (validate(scratch_) != Fault::None) return 2;
    return save_set(scratch_) ? 0 : 2;
  }
  void lss_reset_communication() { request_reset(false); }

  // A value from a source on the device with an authorization of its own (the robot program's
  // F_ref in its RSI packet, gated by rsi.commands_enabled): every rule of an SDO write of the
  // row (range, setter, cross-check, a not-live row refused while correcting; counted in
  // refused_writes() and 0x3008 when refused) except the CAN write lock, which guards the set
  // against another node on the bus. The runtime takes the new set at its next apply.
  WriteResult write_local(std::uint16_t index, std::uint8_t sub, std::int64_t v) {
    std::uint8_t e = 0;
    const ParamDef* row = find_row(index, sub, &e);
    if (row == nullptr || row->source != Source::Config || row->access == Access::Ro || row->type == PType::Str)
      return {canopen::Abort::NoObject, Fault::InvalidParameter};
    if (cell_.status().correcting && !row->live) {
      (void)refuse(canopen::Abort::DeviceState, Fault::ParameterLocked);
      return {canopen::Abort::DeviceState, Fault::ParameterLocked};
    }
    const WriteResult r = write_config_value(active_, scratch_, *row, e, v);
    if (r.abort != canopen::Abort::None) {
      (void)refuse(r.abort, r.fault);
      return r;
    }
    ++generation_;
    return r;
  }

 private:
  enum class Reset : std::uint8_t { None, Node, Communication };

  void send(const hal::CanFrame& f) {
    if (port_.send(f) != hal::IoResult::Ok) ++tx_drops_;
  }

  canopen::Abort refuse(canopen::Abort a, Fault f) {
    ++refused_;
    last_refusal_ = f;
    return a;
  }

  bool writes_allowed() const {
    if (nmt_.state() == canopen::NmtState::PreOperational) return true;
    return unlocked_ && now_ns_ < unlock_deadline_ns_;
  }

  void request_reset(bool node) {
    unlocked_ = false;
    const Reset r = node ? Reset::Node : Reset::Communication;
    if (pending_reset_ != Reset::Node) pending_reset_ = r;
    // Never reset under a moving robot: ask the cell to retract first; tick() resets once it stopped.
    if (cell_.status().correcting) (void)cell_.command(app::Command{app::CommandKind::Retract, {}});
  }

  void reset_communication(std::uint64_t now_ns) {
    node_ = active_.canopen.node_id;
    sdo_.set_node(node_);
    nmt_.set_node(node_);
    if (has_node_id()) nmt_.boot(now_ns);
    else nmt_.halt();
    unlocked_ = false;
    next_tpdo1_ = next_tpdo2_ = now_ns;
    sync1_ = sync2_ = 0;
    rpdo_waiting_ = false;
    hb_seen_ = hb_lost_ = hb_event_ = false;  // the consumer starts again at the next heartbeat
  }

  // CiA 301's PDO editing sequence (§7.5.2.35-36): the mapping changes only while RPDO1 is not
  // valid and its count is 0; the count is set last, checked against the entries; the COB-ID's
  // CAN-ID changes only while not valid (bit 31 may be set and cleared at any time).
  canopen::Abort pdo_edit_rule(std::uint16_t index, std::uint8_t sub, std::int64_t v) const {
    const CanopenConfig& c = active_.canopen;
    const bool valid = (c.rpdo1_cob_id & 0x80000000u) == 0;
    if (index == 0x1400 && sub == 1) {
      const auto n = static_cast<std::uint32_t>(v);
      if (valid && (n & 0x80000000u) == 0 && (n & 0x7FFu) != rpdo_cob(c, node_)) return canopen::Abort::InvalidValue;
      return canopen::Abort::None;
    }
    if (index != 0x1600) return canopen::Abort::None;
    if (valid) return canopen::Abort::DeviceState;
    if (sub == 0) {
      if (v == 0) return canopen::Abort::None;
      CanopenConfig t = c;
      t.rpdo1_map_count = static_cast<std::uint8_t>(v);
      const MapCheck m = check_rpdo_map(t);
      return m == MapCheck::Ok ? canopen::Abort::None : m == MapCheck::TooLong ? canopen::Abort::PdoLength : canopen::Abort::NotMappable;
    }
    if (c.rpdo1_map_count != 0) return canopen::Abort::DeviceState;
    if (v != 0 && rpdo_target(static_cast<std::uint32_t>(v)) == nullptr) return canopen::Abort::NotMappable;
    return canopen::Abort::None;
  }

  // SYNC (operational): a synchronous RPDO received since the last one is applied now, and the
  // synchronous TPDOs go out at their n-th SYNC.
  void on_sync() {
    ++syncs_;
    if (nmt_.state() != canopen::NmtState::Operational) return;
    if (rpdo_waiting_) {
      rpdo_waiting_ = false;
      apply_rpdo(rpdo_frame_);
    }
    const CanopenConfig& c = active_.canopen;
    const CellStatus st = cell_.status();
    if (pdo_synchronous(c.tpdo1_type) && c.tpdo1_period_ms != 0 && sync_due(sync1_, c.tpdo1_type)) send(tpdo1(st));
    if (pdo_synchronous(c.tpdo2_type) && c.tpdo2_period_ms != 0 && sync_due(sync2_, c.tpdo2_type)) send(tpdo2(st));
  }
  static bool sync_due(std::uint8_t& count, std::uint8_t every) {
    if (every <= 1) return true;  // 0 (acyclic: always changed) and 1: every SYNC
    if (++count < every) return false;
    count = 0;
    return true;
  }

  // RPDO1 (operational only, CiA 301): shorter than its mapping -> dropped and counted; longer ->
  // the mapped bytes are used. Synchronous types wait for the next SYNC (the newest frame wins).
  void on_rpdo(const hal::CanFrame& f) {
    if (nmt_.state() != canopen::NmtState::Operational) return;
    ++rpdo_rx_;
    if (f.dlc < rpdo_bytes(active_.canopen)) {
      ++rpdo_short_;
      return;
    }
    if (pdo_synchronous(active_.canopen.rpdo1_type)) {
      rpdo_frame_ = f;
      rpdo_waiting_ = true;
      return;
    }
    apply_rpdo(f);
  }
  // Each mapped value goes through write_local(), the rules of an SDO write of it (range, setter,
  // cross-check, live rule) without the SDO write lock: the mapping itself was written under it.
  void apply_rpdo(const hal::CanFrame& f) {
    const CanopenConfig c = active_.canopen;  // a mapped value may not change the mapping, but copy anyway
    std::uint32_t byte = 0;
    for (std::size_t k = 0; k < c.rpdo1_map_count && k < kRpdoMapEntries; ++k) {
      const ParamDef* row = rpdo_target(c.rpdo1_map[k]);
      const std::uint32_t bytes = (c.rpdo1_map[k] & 0xFFu) / 8u;
      if (row == nullptr) return;  // validate() keeps it from happening
      const std::int64_t v = decode_value(row->type, std::span<const std::uint8_t>(f.data.data() + byte, bytes));
      byte += bytes;
      if (write_local(static_cast<std::uint16_t>(c.rpdo1_map[k] >> 16), static_cast<std::uint8_t>(c.rpdo1_map[k] >> 8), v).abort !=
          canopen::Abort::None)
        ++rpdo_refused_;
    }
  }

  static bool due(std::uint64_t& next, std::uint16_t period_ms, std::uint64_t now) {
    if (period_ms == 0 || now < next) return false;
    next += std::uint64_t{period_ms} * 1000000u;
    if (next <= now) next = now + std::uint64_t{period_ms} * 1000000u;
    return true;
  }

  hal::CanFrame tpdo1(const CellStatus& st) const {
    hal::CanFrame f;
    f.id = kTpdo1Base + node_;
    f.dlc = 8;
    canopen::put_le(std::span<std::uint8_t>(f.data.data(), 4), static_cast<std::uint32_t>(st.force_n.raw()));
    canopen::put_le(std::span<std::uint8_t>(f.data.data() + 4, 4), static_cast<std::uint32_t>(st.correction_mm.raw()));
    return f;
  }
  hal::CanFrame tpdo2(const CellStatus& st) const {
    hal::CanFrame f;
    f.id = kTpdo2Base + node_;
    f.dlc = 8;
    f.data[0] = static_cast<std::uint8_t>(st.state);
    f.data[1] = error_register();
    canopen::put_le(std::span<std::uint8_t>(f.data.data() + 2, 2), static_cast<std::uint16_t>(st.latched));
    canopen::put_le(std::span<std::uint8_t>(f.data.data() + 4, 2), st.loop_us);
    canopen::put_le(std::span<std::uint8_t>(f.data.data() + 6, 2), st.loop_max_us);
    return f;
  }

  // New fault occurrences (counter rises) -> history + EMCY; a cleared latch -> EMCY error reset.
  void watch_faults(const CellStatus& st) {
    if (st.faults != nullptr) {
      for (std::size_t k = 0; k < kFaultTable.size(); ++k) {
        const std::uint32_t c = st.faults->count(kFaultTable[k].code);
        if (c != seen_counts_[k]) {
          // Counted faults recur by design (a dropped frame): record only their first occurrence
          // since boot; latching ones every time.
          const bool first = seen_counts_[k] == 0;
          seen_counts_[k] = c;
          if (first || kFaultTable[k].reaction != Reaction::Count) note_fault(kFaultTable[k].code);
        }
      }
    }
    if (latched_seen_ != Fault::None && st.latched == Fault::None) emcy(Fault::None);
    latched_seen_ = st.latched;
  }

  void record_fault(Fault f) {
    for (std::size_t k = kHistory - 1; k > 0; --k) history_[k] = history_[k - 1];
    history_[0] = (std::uint32_t{static_cast<std::uint16_t>(f)} << 16) | emcy_code(f);
    if (history_count_ < kHistory) ++history_count_;
  }
  void note_fault(Fault f) {
    record_fault(f);
    emcy(f);
  }

  // EMCY: [error code LE, error register, fault number LE, 0, 0, 0]. Sent when pre-operational or
  // operational (CiA 301 §7.2.7); queued faults before boot are recorded but not sent.
  void emcy(Fault f) {
    const auto s = nmt_.state();
    if (s != canopen::NmtState::PreOperational && s != canopen::NmtState::Operational) return;
    hal::CanFrame tx;
    tx.id = kEmcyBase + node_;
    tx.dlc = 8;
    canopen::put_le(std::span<std::uint8_t>(tx.data.data(), 2), emcy_code(f));
    tx.data[2] = error_register();
    canopen::put_le(std::span<std::uint8_t>(tx.data.data() + 3, 2), static_cast<std::uint16_t>(f));
    // Behind the ones still waiting (their order is the faults' order), or now.
    if (emcy_backlog_n_ != 0 || port_.send(tx) != hal::IoResult::Ok) {
      if (emcy_backlog_n_ < emcy_backlog_.size()) emcy_backlog_[emcy_backlog_n_++] = tx;
      else ++emcy_lost_;
    }
  }

  // EMCYs the port refused (bus-off, a full transmit queue) go out, in order, once it takes them
  // again: a fault raised while the controller was bus-off (CanBusOff itself, and what the cell
  // latched meanwhile) still reaches the PLC with its number after the recovery, rather than only
  // in 0x1003. At most kHistory wait; later ones are counted in emcy_lost() (0x1003 has them).
  void flush_emcy() {
    std::size_t k = 0;
    while (k < emcy_backlog_n_ && port_.send(emcy_backlog_[k]) == hal::IoResult::Ok) ++k;
    if (k == 0) return;
    for (std::size_t j = k; j < emcy_backlog_n_; ++j) emcy_backlog_[j - k] = emcy_backlog_[j];
    emcy_backlog_n_ -= k;
  }

  // Writes a set as the next record; a failure is counted and raised (StoreWriteFailed).
  bool save_set(const ParamSet& set) {
    const std::size_t n = encode_record(set, seq_ + 1, std::span<std::uint8_t>(record_));
    if (n == 0 || store_.save(std::span<const std::uint8_t>(record_.data(), n)) != hal::IoResult::Ok) {
      ++store_failures_;
      note_fault(Fault::StoreWriteFailed);
      return false;
    }
    ++seq_;
    store_corrupt_ = false;
    return true;
  }

  // The set in the store (true), decoded into out; false when there is none or it is unreadable.
  bool stored_set(ParamSet& out) {
    const std::int32_t n = store_.load(std::span<std::uint8_t>(record_));
    if (n <= 0) return false;
    return decode_record(std::span<const std::uint8_t>(record_.data(), static_cast<std::size_t>(n)), out).status ==
           RecordStatus::Ok;
  }

  // Every stored value of the rows with lo <= index <= hi, from src into dst.
  static void copy_group(const ParamSet& src, ParamSet& dst, std::uint16_t lo, std::uint16_t hi) {
    for (const ParamDef& r : kParamTable) {
      if (r.source != Source::Config || r.index < lo || r.index > hi) continue;
      if (r.type == PType::Str) {
        if (r.sset != nullptr && r.sget != nullptr) (void)r.sset(dst, r.sget(src));
        continue;
      }
      if (r.set == nullptr || r.get == nullptr) continue;
      const unsigned n = r.count == 0 ? 1u : r.count;
      for (unsigned i = 0; i < n; ++i) (void)r.set(dst, static_cast<std::uint8_t>(i), r.get(src, static_cast<std::uint8_t>(i)));
    }
  }

  // CiA 301 heartbeat consumer: from the first heartbeat on, a gap longer than the time is a loss.
  void supervise_heartbeat(std::uint64_t now_ns) {
    const std::uint64_t ms = active_.canopen.heartbeat_consumer & 0xFFFFu;
    if (ms == 0 || !hb_seen_ || hb_lost_) return;
    if (now_ns - last_hb_ns_ <= ms * 1'000'000u) return;
    hb_lost_ = true;
    hb_event_ = true;
    ++hb_losses_;
    on_communication_error();
  }

  std::int64_t device_value(const ParamDef& row, std::uint8_t e) const {
    const CellStatus st = cell_.status();
    switch (row.index) {
      case 0x1001: return error_register();
      case 0x1003: return row.sub == 0 ? static_cast<std::int64_t>(history_count_) : (e < history_count_ ? history_[e] : 0);
      case 0x3000: return st.force_n.raw();
      case 0x3001: return st.correction_mm.raw();
      case 0x3002: return static_cast<std::int64_t>(st.state);
      case 0x3003: return static_cast<std::int64_t>(st.latched);
      case 0x3004: return st.loop_us;
      case 0x3005: return st.loop_max_us;
      case 0x3006: return st.overruns;
      case 0x3007: return st.f_ref_now_n.raw();
      case 0x3008: return static_cast<std::int64_t>(last_refusal_);
      case 0x3009: return st.robot_commands;
      case 0x300A: return st.robot_commands_refused;
      case 0x300B: return st.passes_learnt;
      case 0x1F56: return program_id_;
      case 0x1018:
        if (row.sub == 4) return serial_;
        return eval_default(row.device_default, node_);
      default: return eval_default(row.device_default, node_);  // constants: identity, COB-IDs, mappings
    }
  }

  canopen::Abort device_write(const ParamDef& row, std::int64_t v, const CellStatus& st) {
    if (v > row.max) return canopen::Abort::ValueTooHigh;
    if (v < row.min) return canopen::Abort::ValueTooLow;
    switch (row.index) {
      case 0x1003:  // only "write 0 to sub 0" exists; CiA 301: any other value is 0x06090030
        if (v != 0) return canopen::Abort::InvalidValue;
        history_count_ = 0;
        return canopen::Abort::None;
      case 0x1010:
      case 0x1011: {
        if (static_cast<std::uint32_t>(v) != (row.index == 0x1010 ? kSaveSignature : kLoadSignature))
          return canopen::Abort::CannotStore;  // CiA 301: wrong signature -> 0x08000020
        if (!writes_allowed()) return refuse(canopen::Abort::CannotStore, Fault::ParameterLocked);
        if (st.correcting) return refuse(canopen::Abort::DeviceState, Fault::ParameterLocked);
        const ParamSet& source = row.index == 0x1010 ? active_ : default_set_;
        // sub 1: every parameter; sub 2 the communication group (0x1000-0x1FFF), sub 3 the
        // application group (0x2000-0x5FFF): that group from `source`, the other as stored.
        const ParamSet* what = &source;
        if (row.sub != 1) {
          if (!stored_set(scratch_)) scratch_ = default_set_;
          copy_group(source, scratch_, row.sub == 2 ? 0x1000 : 0x2000, row.sub == 2 ? 0x1FFF : 0x5FFF);
          if (validate(scratch_) != Fault::None) return canopen::Abort::ParamIncompatible;
          what = &scratch_;
        }
        return save_set(*what) ? canopen::Abort::None : canopen::Abort::HardwareError;
      }
      case 0x1F51:  // CiA 302-3 program control, as the running application answers it
        if (v == 1) return canopen::Abort::None;                     // start: running already
        if (v == 3 || !has_bootloader_) return canopen::Abort::DeviceState;  // clear: not while running
        if (st.correcting) return canopen::Abort::DeviceState;       // never mid-pass
        bootloader_requested_ = true;                                 // the board restarts after this answer
        return canopen::Abort::None;
      case 0x2000:
        unlocked_ = static_cast<std::uint32_t>(v) == kUnlockSignature;
        unlock_deadline_ns_ = now_ns_ + kUnlockTimeoutNs;
        return canopen::Abort::None;
      default: break;
    }
    app::CommandKind k = app::CommandKind::None;
    switch (row.index) {
      case 0x2010: k = app::CommandKind::Enable; break;
      case 0x2011: k = app::CommandKind::Approach; break;
      case 0x2012: k = app::CommandKind::Retract; break;
      case 0x2013: k = app::CommandKind::Reset; break;
      case 0x2014: k = app::CommandKind::Tare; break;
      case 0x2015: k = app::CommandKind::ForgetPath; break;
      default: return canopen::Abort::UnsupportedAccess;
    }
    const app::Command cmd{k, fx::q16::from_int(static_cast<std::int32_t>(v))};
    return cell_.command(cmd) ? canopen::Abort::None : canopen::Abort::DeviceState;
  }

  Port& port_;
  Store& store_;
  Cell& cell_;
  ParamSet active_ = default_param_set();
  ParamSet scratch_{};
  static constexpr ParamSet default_set_ = default_param_set();
  canopen::SdoServer sdo_{};
  canopen::Nmt nmt_{};
  canopen::LssSlave lss_{};
  std::uint32_t serial_ = 0;
  std::uint8_t first_node_id_ = CanopenConfig{}.node_id;
  std::uint8_t node_ = 0;
  std::uint64_t now_ns_ = 0;
  std::uint32_t generation_ = 0;
  std::uint32_t seq_ = 0;
  LoadResult last_load_{};
  bool store_corrupt_ = false;
  bool boot_emcy_ = false;
  bool unlocked_ = false;
  std::uint64_t unlock_deadline_ns_ = 0;
  Reset pending_reset_ = Reset::None;
  std::uint64_t next_tpdo1_ = 0, next_tpdo2_ = 0;
  std::uint8_t sync1_ = 0, sync2_ = 0;  // SYNCs since the last synchronous TPDO1/TPDO2
  hal::CanFrame rpdo_frame_{};
  bool rpdo_waiting_ = false;
  std::uint32_t rpdo_rx_ = 0, rpdo_short_ = 0, rpdo_refused_ = 0, syncs_ = 0;
  std::array<std::uint32_t, kHistory> history_{};
  std::size_t history_count_ = 0;
  std::array<std::uint32_t, kFaultTable.size()> seen_counts_{};
  Fault latched_seen_ = Fault::None;
  Fault last_refusal_ = Fault::None;
  std::uint32_t refused_ = 0, store_failures_ = 0, tx_drops_ = 0;
  std::array<hal::CanFrame, kHistory> emcy_backlog_{};
  std::size_t emcy_backlog_n_ = 0;
  std::uint32_t emcy_lost_ = 0;
  std::uint32_t program_id_ = 0;
  std::uint64_t last_hb_ns_ = 0;
  bool hb_seen_ = false, hb_lost_ = false, hb_event_ = false;
  std::uint32_t hb_losses_ = 0;
  std::uint32_t comm_error_transitions_ = 0;
  bool has_bootloader_ = false, bootloader_requested_ = false;
  std::array<std::uint8_t, kMaxRecord> record_{};
};

}  // namespace bf::params
