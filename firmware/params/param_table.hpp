// THE parameter table: the single source of truth for every configurable value of the cell.
// The firmware object dictionary (param_dictionary.hpp), the host tool (`beltforce param`), the
// generated docs/parameters.md and the generated EDS docs/beltforce.eds all read these rows.
// Defaults are never written here: a Config row's default is its getter applied to
// default_param_set(), i.e. to the default config objects (control::default_fuzzy_pid_config()...).
//
// A row is one CANopen entry (count == 0: the value at `sub`) or an array of `count` entries at
// sub-indices sub .. sub+count-1 (the element index passed to get/set is 0-based). An object whose
// rows start above sub-index 0 gets an implicit sub-index 0 "highest sub-index supported"
// (UNSIGNED8, ro), as CiA 301 requires of ARRAY and RECORD objects.
//
// Indices never change meaning once released (stored sets and EDS files refer to them); retired
// ones stay reserved. Ranges: 0x1000-0x1FFF CiA 301 communication profile, 0x2000 access and
// commands, 0x21xx controller, 0x22xx cell, 0x23xx gravity compensation / belt frame, 0x24xx
// force sensor, 0x25xx RSI link, 0x2Fxx this node's
// CANopen settings, 0x30xx telemetry (read-only, mapped into the TPDOs).
//
// Writes: a setter stores one value into a candidate copy of the set (returning Invalid or
// Incompatible when the single value already cannot be right); the whole candidate is then
// cross-checked (param_rules.hpp) before it replaces the active set.
#pragma once

#ifndef BF_VERSION
#error "BF_VERSION comes from the build (cmake/BuildId.cmake)"
#endif

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/params/param_set.hpp"
#include "firmware/params/param_types.hpp"

namespace bf::params {

using Getter = std::int64_t (*)(const ParamSet& p, std::uint8_t i);
using Setter = Check (*)(ParamSet& p, std::uint8_t i, std::int64_t v);

// Whether the rows carry their descriptions. The host tools need them (docs, EDS, `beltforce
// param`); the device never serves them, so bare-metal images (arm-none-eabi) leave them out:
// 12.7 KB of flash on the NUCLEO. Set BF_PARAM_DOCS to override.
#ifndef BF_PARAM_DOCS
#if defined(__arm__) && !defined(__linux__)
#define BF_PARAM_DOCS 0
#else
#define BF_PARAM_DOCS 1
#endif
#endif

// A row's description: kept or dropped at compile time (a dropped literal is never emitted: the
// constant table stores no pointer to it).
struct ParamDoc {
  std::string_view text{};
  constexpr ParamDoc() = default;
  constexpr ParamDoc(const char* s) : text(BF_PARAM_DOCS ? std::string_view(s) : std::string_view{}) {}  // NOLINT: implicit by design
  constexpr operator std::string_view() const { return text; }
};

struct ParamDef {
  std::uint16_t index;
  std::uint8_t sub;
  std::uint8_t count;  // 0: single value at sub; n: array of n values at sub .. sub+n-1
  PType type;
  Access access;
  Source source;
  bool live;           // may be written while the cell is correcting (APPROACH, FORCE, RETRACT)
  std::int64_t min, max;  // accepted range in stored units (Q16: raw, i.e. value * 65536)
  std::string_view name, unit;
  ParamDoc description;
  Getter get;          // Config rows only (not strings)
  Setter set;          // Config rows with write access only (not strings)
  std::string_view device_default{};  // Device rows: EDS DefaultValue (may use $NODEID)
  // Config strings (PType::Str, at most `max` characters): the text and its setter.
  std::string_view (*sget)(const ParamSet& p) = nullptr;
  Check (*sset)(ParamSet& p, std::string_view v) = nullptr;
};

// Stored entries of a row: one per value; a string takes one per 4 characters (record layout 2).
constexpr unsigned stored_entries(const ParamDef& r) {
  if (r.type == PType::Str) return static_cast<unsigned>((r.max + 3) / 4);
  return r.count == 0 ? 1u : r.count;
}

namespace detail {
constexpr std::int64_t q(long double v) { return static_cast<std::int64_t>(v * 65536.0L + (v >= 0 ? 0.5L : -0.5L)); }
// One base point of an axis. When the new points are not strictly increasing the point is still
// stored but the axis's reciprocal gaps are left stale: control::valid() then refuses the whole
// set (a write answers "parameter incompatibility"), while a stored set loaded point by point
// passes through such intermediate states and is consistent again after its last point.
constexpr Check axis_point(control::FuzzyAxis& a, std::uint8_t i, std::int64_t v) {
  auto pts = a.points;
  pts[i] = fx::q16::from_raw(static_cast<std::int32_t>(v));
  if (!a.set_points(pts)) a.points = pts;
  return Check::Ok;
}
constexpr std::uint8_t selection_mask(const app::CellConfig& c) {
  std::uint8_t m = 0;
  for (std::size_t k = 0; k < app::kAxes; ++k)
    if (c.selection[k] != 0) m = static_cast<std::uint8_t>(m | (1u << k));
  return m;
}
}  // namespace detail

// Binding helpers: each names the field once (as an expression of `p` and the element index `i`)
// and expands to the getter and the setter. Macros only because a lambda cannot be generated from
// a field path otherwise; they are #undef'd at the end of this header.
#define BF_Q16(expr)                                                                              \
  [](const ParamSet& p, std::uint8_t i) -> std::int64_t { (void)i; return (expr).raw(); },        \
  [](ParamSet& p, std::uint8_t i, std::int64_t v) -> Check {                                      \
    (void)i; (expr) = fx::q16::from_raw(static_cast<std::int32_t>(v)); return Check::Ok; }
#define BF_INT(expr, T)                                                                           \
  [](const ParamSet& p, std::uint8_t i) -> std::int64_t { (void)i; return static_cast<std::int64_t>(expr); }, \
  [](ParamSet& p, std::uint8_t i, std::int64_t v) -> Check { (void)i; (expr) = static_cast<T>(v); return Check::Ok; }
// A PDO transmission type: 0..240 synchronous, 254/255 event-driven; 241..253 reserved (CiA 301).
#define BF_PDO_TYPE(expr)                                                                         \
  [](const ParamSet& p, std::uint8_t i) -> std::int64_t { (void)i; return (expr); },              \
  [](ParamSet& p, std::uint8_t i, std::int64_t v) -> Check {                                      \
    (void)i; if (v > 240 && v < 254) return Check::Invalid; (expr) = static_cast<std::uint8_t>(v); return Check::Ok; }
// An RPDO COB-ID: stored with ID 0 when it is 0x200 + node ID (the predefined set follows the
// node ID), read back as the ID in use; 29-bit IDs (bit 29) are not supported.
#define BF_RPDO_COB(expr)                                                                         \
  [](const ParamSet& p, std::uint8_t i) -> std::int64_t {                                         \
    (void)i; return (expr) | (((expr) & 0x7FFu) == 0 ? 0x200u + p.canopen.node_id : 0u); },      \
  [](ParamSet& p, std::uint8_t i, std::int64_t v) -> Check {                                      \
    (void)i; const auto c = static_cast<std::uint32_t>(v); if ((c & 0x3FFFF800u) != 0) return Check::Invalid; \
    (expr) = (c & 0x7FFu) == 0x200u + p.canopen.node_id ? (c & ~0x7FFu) : c; return Check::Ok; }
#define BF_AXIS(axis)                                                                             \
  [](const ParamSet& p, std::uint8_t i) -> std::int64_t { return (axis).points[i].raw(); },       \
  [](ParamSet& p, std::uint8_t i, std::int64_t v) -> Check { return detail::axis_point((axis), i, v); }
#define BF_RULES(out)                                                                             \
  [](const ParamSet& p, std::uint8_t i) -> std::int64_t { return (out).rules[i / 7u][i % 7u]; },  \
  [](ParamSet& p, std::uint8_t i, std::int64_t v) -> Check {                                      \
    (out).rules[i / 7u][i % 7u] = static_cast<std::int8_t>(v); return Check::Ok; }

namespace detail {
// "1.2.3" -> 0x00010002: CiA 301 0x1018:3, major revision in the high word, minor in the low one.
constexpr std::uint32_t revision_of(std::string_view v) {
  std::uint32_t part[2] = {0, 0};
  std::size_t k = 0;
  for (std::size_t i = 0; i < v.size() && k < 2; ++i) {
    if (v[i] >= '0' && v[i] <= '9') part[k] = (part[k] * 10 + static_cast<std::uint32_t>(v[i] - '0')) & 0xFFFFu;
    else if (v[i] == '.') ++k;
    else break;
  }
  return part[0] << 16 | part[1];
}
constexpr std::array<char, 10> hex_text(std::uint32_t v) {
  std::array<char, 10> t{'0', 'x'};
  for (int i = 0; i < 8; ++i) t[static_cast<std::size_t>(9 - i)] = "0123456789ABCDEF"[(v >> (4 * i)) & 0xFu];
  return t;
}
}  // namespace detail
// The revision comes from the project version too (cmake/BuildId.cmake); the parameter layout
// version is the EDS's FileRevision.
inline constexpr std::uint32_t kRevision = detail::revision_of(BF_VERSION);
inline constexpr std::array<char, 10> kRevisionText = detail::hex_text(kRevision);

using detail::q;
inline constexpr std::int64_t kQMax = 32767LL * 65536;  // largest whole-number Q16 bound used

// clang-format off
inline constexpr ParamDef kParamRows[] = {
  // ---- CiA 301 communication profile ----
  {0x1000, 0, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "device_type", "",
   "CiA 301 device type: 0, no standard device profile", nullptr, nullptr, "0x00000000"},
  {0x1001, 0, 0, PType::U8, Access::Ro, Source::Device, false, 0, 0xFF, "error_register", "bits",
   "CiA 301 error register: bit 0 generic (a latched fault or a corrupt store), bit 4 communication (RSI, CAN), bit 7 manufacturer (sensor, control, parameters)",
   nullptr, nullptr, "0"},
  {0x1003, 0, 0, PType::U8, Access::Rw, Source::Device, false, 0, 8, "fault_history.count", "",
   "number of entries in the fault history (0..8); write 0 to clear it (any other value: abort 0x06090030)", nullptr, nullptr, "0"},
  {0x1003, 1, 8, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "fault_history", "",
   "pre-defined error field, newest first: bits 0-15 CiA 301 error code class, bits 16-31 the stable beltforce fault number (faults.hpp)",
   nullptr, nullptr, "0"},
  {0x1005, 0, 0, PType::U32, Access::Rw, Source::Config, false, 0x001, 0x7FF, "canopen.sync_cob_id", "",
   "COB-ID of the SYNC this node consumes (bit 30 = 0: it produces none); synchronous RPDOs apply and synchronous TPDOs are sent at it",
   BF_INT(p.canopen.sync_cob_id, std::uint32_t)},
  {0x1008, 0, 0, PType::Str, Access::Ro, Source::Device, false, 0, 0, "device_name", "", "manufacturer device name",
   nullptr, nullptr, "beltforce"},
  {0x1009, 0, 0, PType::Str, Access::Ro, Source::Device, false, 0, 0, "hardware_version", "", "manufacturer hardware version (the board)",
   nullptr, nullptr, "generic"},
  {0x100A, 0, 0, PType::Str, Access::Ro, Source::Device, false, 0, 0, "software_version", "", "manufacturer software version",
   nullptr, nullptr, BF_VERSION},
  {0x1010, 1, 0, PType::U32, Access::Rw, Source::Device, false, 0, 0xFFFFFFFF, "store.all", "",
   "write the signature 0x65766173 (\"save\") to store the active set; reads 1 (saves on command)", nullptr, nullptr, "0x00000001"},
  {0x1010, 2, 0, PType::U32, Access::Rw, Source::Device, false, 0, 0xFFFFFFFF, "store.communication", "",
   "write \"save\" (0x65766173) to store the communication parameters (0x1000-0x1FFF) of the active set, the rest as stored; reads 1", nullptr, nullptr, "0x00000001"},
  {0x1010, 3, 0, PType::U32, Access::Rw, Source::Device, false, 0, 0xFFFFFFFF, "store.application", "",
   "write \"save\" to store the application parameters (0x2000-0x5FFF) of the active set, the rest as stored; reads 1", nullptr, nullptr, "0x00000001"},
  {0x1011, 1, 0, PType::U32, Access::Rw, Source::Device, false, 0, 0xFFFFFFFF, "restore.all", "",
   "write the signature 0x64616F6C (\"load\") to store the defaults; they take effect at the next NMT reset node", nullptr, nullptr, "0x00000001"},
  {0x1011, 2, 0, PType::U32, Access::Rw, Source::Device, false, 0, 0xFFFFFFFF, "restore.communication", "",
   "write \"load\" (0x64616F6C) to store the defaults of the communication parameters, the rest as stored; effective at the next NMT reset node", nullptr, nullptr, "0x00000001"},
  {0x1011, 3, 0, PType::U32, Access::Rw, Source::Device, false, 0, 0xFFFFFFFF, "restore.application", "",
   "write \"load\" to store the defaults of the application parameters, the rest as stored; effective at the next NMT reset node", nullptr, nullptr, "0x00000001"},
  {0x1014, 0, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "emcy.cob_id", "",
   "EMCY COB-ID: 0x80 + node ID (fixed: it follows the node ID)", nullptr, nullptr, "$NODEID+0x80"},
  {0x1016, 1, 0, PType::U32, Access::Rw, Source::Config, false, 0, 0x007FFFFF, "canopen.heartbeat_consumer", "",
   "heartbeat consumer: the PLC's node ID << 16 | its heartbeat time in ms (0 = off); supervised from its first heartbeat: silent longer while the cell corrects is fault 506 with a retract",
   BF_INT(p.canopen.heartbeat_consumer, std::uint32_t)},
  {0x1017, 0, 0, PType::U16, Access::Rw, Source::Config, true, 0, 60000, "canopen.heartbeat_ms", "ms",
   "producer heartbeat time, 0 = off", BF_INT(p.canopen.heartbeat_ms, std::uint16_t)},
  {0x1018, 1, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "identity.vendor_id", "",
   "CiA vendor ID: 0, none assigned to this open-source project", nullptr, nullptr, "0x00000000"},
  {0x1018, 2, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "identity.product_code", "",
   "product code (\"BF\" 0x0001)", nullptr, nullptr, "0x42460001"},
  {0x1018, 3, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "identity.revision", "",
   "revision: major << 16 | minor of the software version (0x100A)", nullptr, nullptr,
   std::string_view(kRevisionText.data(), kRevisionText.size())},
  {0x1018, 4, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "identity.serial", "",
   "serial number identifying the device (LSS address): the MCU's unique ID folded by CRC-32, beltforced's --serial or its machine-id; 0 when the board has none", nullptr, nullptr, "0x00000000"},
  {0x1029, 1, 0, PType::U8, Access::Rw, Source::Config, true, 0, 2, "canopen.comm_error_behaviour", "",
   "CiA 301 error behaviour on a communication error (CAN bus-off, the PLC's heartbeat lost) while operational: 0 enter pre-operational (PDOs stop), 1 no state change (default: TPDO2 keeps reporting the FAULT), 2 enter stopped (SDO silent too); the cell's own reaction (retract) is the same in each",
   BF_INT(p.canopen.comm_error_behaviour, std::uint8_t)},
  {0x1200, 1, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "sdo_server.cob_id_rx", "",
   "SDO server: COB-ID client to server, 0x600 + node ID", nullptr, nullptr, "$NODEID+0x600"},
  {0x1200, 2, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "sdo_server.cob_id_tx", "",
   "SDO server: COB-ID server to client, 0x580 + node ID", nullptr, nullptr, "$NODEID+0x580"},
  {0x1400, 1, 0, PType::U32, Access::Rw, Source::Config, false, 0, 0xFFFFFFFF, "rpdo1.cob_id", "",
   "RPDO1 COB-ID: bit 31 = 1 not valid (default); 0x200 + node ID follows the node ID. Change the ID only while not valid (CiA 301); refused inside the sensor's 16 IDs or a restricted COB-ID",
   BF_RPDO_COB(p.canopen.rpdo1_cob_id)},
  {0x1400, 2, 0, PType::U8, Access::Rw, Source::Config, false, 0, 0xFF, "rpdo1.transmission_type", "",
   "254/255: applied on receipt; 0..240: applied at the next SYNC (241..253 refused)", BF_PDO_TYPE(p.canopen.rpdo1_type)},
  {0x1600, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, kRpdoMapEntries, "rpdo1.map_count", "",
   "number of objects mapped into RPDO1; write 0, then the entries, then the count, while RPDO1 is not valid (CiA 301)",
   BF_INT(p.canopen.rpdo1_map_count, std::uint8_t)},
  {0x1600, 1, kRpdoMapEntries, PType::U32, Access::Rw, Source::Config, false, 0, 0xFFFFFFFF, "rpdo1.map", "",
   "RPDO1 mapping entries: index << 16 | sub-index << 8 | bit length; mappable are the parameters writable while the cell corrects (e.g. 0x22000020 cell.f_ref_n), at 8, 16 or 32 bits, 64 bits in all",
   [](const ParamSet& p, std::uint8_t i) -> std::int64_t { return p.canopen.rpdo1_map[i]; },
   [](ParamSet& p, std::uint8_t i, std::int64_t v) -> Check { p.canopen.rpdo1_map[i] = static_cast<std::uint32_t>(v); return Check::Ok; }},
  {0x1800, 1, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "tpdo1.cob_id", "",
   "TPDO1 COB-ID: 0x180 + node ID (RTR not allowed)", nullptr, nullptr, "$NODEID+0x40000180"},
  {0x1800, 2, 0, PType::U8, Access::Rw, Source::Config, true, 0, 0xFF, "tpdo1.transmission_type", "",
   "254/255: event-driven, sent every event time while operational; 1..240: at every n-th SYNC; 0: at every SYNC (241..253 refused)",
   BF_PDO_TYPE(p.canopen.tpdo1_type)},
  {0x1800, 5, 0, PType::U16, Access::Rw, Source::Config, true, 0, 60000, "tpdo1.event_time_ms", "ms",
   "TPDO1 (force, correction) period, 0 = off", BF_INT(p.canopen.tpdo1_period_ms, std::uint16_t)},
  {0x1801, 1, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "tpdo2.cob_id", "",
   "TPDO2 COB-ID: 0x280 + node ID (RTR not allowed)", nullptr, nullptr, "$NODEID+0x40000280"},
  {0x1801, 2, 0, PType::U8, Access::Rw, Source::Config, true, 0, 0xFF, "tpdo2.transmission_type", "",
   "254/255: event-driven, sent every event time while operational; 1..240: at every n-th SYNC; 0: at every SYNC (241..253 refused)",
   BF_PDO_TYPE(p.canopen.tpdo2_type)},
  {0x1801, 5, 0, PType::U16, Access::Rw, Source::Config, true, 0, 60000, "tpdo2.event_time_ms", "ms",
   "TPDO2 (state, fault, loop timing) period, 0 = off", BF_INT(p.canopen.tpdo2_period_ms, std::uint16_t)},
  {0x1A00, 1, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "tpdo1.map1", "", "TPDO1 bytes 0-3: 0x3000 force", nullptr, nullptr, "0x30000020"},
  {0x1A00, 2, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "tpdo1.map2", "", "TPDO1 bytes 4-7: 0x3001 correction", nullptr, nullptr, "0x30010020"},
  {0x1A01, 1, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "tpdo2.map1", "", "TPDO2 byte 0: 0x3002 cell state", nullptr, nullptr, "0x30020008"},
  {0x1A01, 2, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "tpdo2.map2", "", "TPDO2 byte 1: 0x1001 error register", nullptr, nullptr, "0x10010008"},
  {0x1A01, 3, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "tpdo2.map3", "", "TPDO2 bytes 2-3: 0x3003 latched fault", nullptr, nullptr, "0x30030010"},
  {0x1A01, 4, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "tpdo2.map4", "", "TPDO2 bytes 4-5: 0x3004 loop time", nullptr, nullptr, "0x30040010"},
  {0x1A01, 5, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "tpdo2.map5", "", "TPDO2 bytes 6-7: 0x3005 longest loop time", nullptr, nullptr, "0x30050010"},

  // ---- CiA 302-3 program download (the application's side; the bootloader serves the rest) ----
  {0x1F51, 1, 0, PType::U8, Access::Rw, Source::Device, false, 0, 3, "program.control", "",
   "CiA 302-3 program control: reads 1 (running); write 0 (stop) or 2 (reset) to restart into the bootloader for an update over CAN (boards with the bootloader; refused while the cell corrects), 1 (start) is accepted, 3 (clear) refused while running",
   nullptr, nullptr, "1"},
  {0x1F56, 1, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "program.software_id", "",
   "CiA 302-3 program software identification: CRC-32 of the running image's body as the bootloader verified it (0 on a board without the bootloader)",
   nullptr, nullptr, "0"},

  // ---- access and commands ----
  {0x2000, 0, 0, PType::U32, Access::Wo, Source::Device, false, 0, 0xFFFFFFFF, "access.unlock", "",
   "write 0x6B6C6E75 (\"unlk\") to allow parameter writes while operational (until any NMT state change, reset or 60 s without a write); any other value locks again",
   nullptr, nullptr, "0"},
  {0x2010, 0, 0, PType::U8, Access::Wo, Source::Device, false, 0, 1, "cmd.enable", "", "1: allow corrections, 0: disable", nullptr, nullptr, "0"},
  {0x2011, 0, 0, PType::U8, Access::Wo, Source::Device, false, 1, 1, "cmd.approach", "", "write 1: IDLE -> APPROACH (cell enabled)", nullptr, nullptr, "1"},
  {0x2012, 0, 0, PType::U8, Access::Wo, Source::Device, false, 1, 1, "cmd.retract", "", "write 1: APPROACH / FORCE -> RETRACT", nullptr, nullptr, "1"},
  {0x2013, 0, 0, PType::U8, Access::Wo, Source::Device, false, 1, 1, "cmd.reset", "", "write 1: FAULT -> IDLE once the fault motion has ended", nullptr, nullptr, "1"},
  {0x2014, 0, 0, PType::U8, Access::Wo, Source::Device, false, 1, 1, "cmd.tare", "", "write 1: capture the sensor bias (IDLE, out of contact)", nullptr, nullptr, "1"},
  {0x2015, 0, 0, PType::U8, Access::Wo, Source::Device, false, 1, 1, "cmd.forget_path", "", "write 1: discard the learnt feedforward along the pass (a new program or blade type); any state", nullptr, nullptr, "1"},

  // ---- controller: dual fuzzy PID (firmware/control) ----
  {0x2100, 0, 0, PType::Q16, Access::Rw, Source::Config, true, q(-10), q(10), "control.kp0", "u/N",
   "base proportional gain Kp0; u = control.output_unit_mm of correction per cycle (gain changes are bumpless: the integral stores Ki*e, not e)", BF_Q16(p.cell.pid.base.kp)},
  {0x2101, 0, 0, PType::Q16, Access::Rw, Source::Config, true, q(-10), q(10), "control.ki0", "u/(N*s)",
   "base integral gain Ki0", BF_Q16(p.cell.pid.base.ki)},
  {0x2102, 0, 0, PType::Q16, Access::Rw, Source::Config, true, q(-10), q(10), "control.kd0", "u/N",
   "base derivative gain Kd0 (derivative on the measurement)", BF_Q16(p.cell.pid.base.kd)},
  {0x2103, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, 2, "control.mode", "",
   "0 fixed-gain PID, 1 fuzzy PID (FC1), 2 dual fuzzy PID (FC1 + FC2)", BF_INT(p.cell.pid.mode, control::TuningMode)},
  {0x2104, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "control.delta_on_n", "N",
   "FC2 switches on when |e| >= delta_on (eq. 13)", BF_Q16(p.cell.pid.delta_on)},
  {0x2105, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "control.delta_off_n", "N",
   "FC2 switches off when |e| < delta_off (hysteresis; delta_off < delta_on)", BF_Q16(p.cell.pid.delta_off)},
  {0x2106, 1, 3, PType::Q16, Access::Rw, Source::Config, false, q(-10), q(10), "control.gain_min", "u/N, u/(N*s), u/N",
   "lower clamp of the scheduled Kp, Ki, Kd", BF_Q16(i == 0 ? p.cell.pid.gain_min.kp : i == 1 ? p.cell.pid.gain_min.ki : p.cell.pid.gain_min.kd)},
  {0x2107, 1, 3, PType::Q16, Access::Rw, Source::Config, false, q(-10), q(10), "control.gain_max", "u/N, u/(N*s), u/N",
   "upper clamp of the scheduled Kp, Ki, Kd (checked against eq. 21)", BF_Q16(i == 0 ? p.cell.pid.gain_max.kp : i == 1 ? p.cell.pid.gain_max.ki : p.cell.pid.gain_max.kd)},
  {0x2108, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(10), "control.i_limit", "u",
   "integral term limit |I| (controller units per cycle)", BF_Q16(p.cell.pid.i_limit)},
  {0x2109, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.001), q(10), "control.output_unit_mm", "mm",
   "mm of correction per unit of the PID sum (the unit u of the gains; docs/controller.md)", BF_Q16(p.cell.pid.output_unit_mm)},
  {0x210A, 0, 0, PType::Bool, Access::Rw, Source::Config, false, 0, 1, "control.fc2_scales_limit", "",
   "FC2 on: lambda_p also scales this cycle's correction limit (where FC2 acts the limit binds, so Kp alone would change nothing)", BF_INT(p.cell.pid.fc2_scales_limit, bool)},
  {0x2110, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(-1000), q(1000), "fc1.e.points", "N",
   "FC1 e domain: base points (term peaks) NB..PB, strictly increasing", BF_AXIS(p.cell.pid.fc1_e)},
  {0x2111, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(-1000), q(1000), "fc1.ec.points", "N/cycle",
   "FC1 ec domain: base points NB..PB, strictly increasing", BF_AXIS(p.cell.pid.fc1_ec)},
  {0x2112, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(-1000), q(1000), "fc2.e.points", "N",
   "FC2 e domain: base points NB..PB, strictly increasing", BF_AXIS(p.cell.pid.fc2_e)},
  {0x2113, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(-1000), q(1000), "fc2.ec.points", "N/cycle",
   "FC2 ec domain: base points NB..PB, strictly increasing", BF_AXIS(p.cell.pid.fc2_ec)},
  {0x2120, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(-10), q(10), "fc1.dkp.outputs", "u/N",
   "FC1 dKp output singletons NB..PB", BF_Q16(p.cell.pid.dkp.singletons[i])},
  {0x2121, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(-10), q(10), "fc1.dki.outputs", "u/(N*s)",
   "FC1 dKi output singletons NB..PB", BF_Q16(p.cell.pid.dki.singletons[i])},
  {0x2122, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(-10), q(10), "fc1.dkd.outputs", "u/N",
   "FC1 dKd output singletons NB..PB", BF_Q16(p.cell.pid.dkd.singletons[i])},
  {0x2123, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(0), q(10), "fc2.lambda_p.outputs", "1",
   "FC2 lambda_p output singletons NB..PB", BF_Q16(p.cell.pid.lambda_p.singletons[i])},
  {0x2124, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(0), q(10), "fc2.lambda_d.outputs", "1",
   "FC2 lambda_d output singletons NB..PB", BF_Q16(p.cell.pid.lambda_d.singletons[i])},
  {0x2130, 1, 49, PType::U8, Access::Rw, Source::Config, false, 0, 6, "fc1.dkp.rules", "term",
   "Table 1 dKp rule base, row-major: entry 7*e_term + ec_term names the output term (0 NB .. 6 PB)", BF_RULES(p.cell.pid.dkp)},
  {0x2131, 1, 49, PType::U8, Access::Rw, Source::Config, false, 0, 6, "fc1.dki.rules", "term",
   "Table 1 dKi rule base, row-major (7*e_term + ec_term)", BF_RULES(p.cell.pid.dki)},
  {0x2132, 1, 49, PType::U8, Access::Rw, Source::Config, false, 0, 6, "fc1.dkd.rules", "term",
   "Table 1 dKd rule base, row-major (7*e_term + ec_term)", BF_RULES(p.cell.pid.dkd)},
  {0x2133, 1, 49, PType::U8, Access::Rw, Source::Config, false, 0, 6, "fc2.lambda_p.rules", "term",
   "Table 2 lambda_p rule base, row-major (7*e_term + ec_term)", BF_RULES(p.cell.pid.lambda_p)},
  {0x2134, 1, 49, PType::U8, Access::Rw, Source::Config, false, 0, 6, "fc2.lambda_d.rules", "term",
   "Table 2 lambda_d rule base, row-major (7*e_term + ec_term)", BF_RULES(p.cell.pid.lambda_d)},
  {0x2140, 0, 0, PType::Bool, Access::Rw, Source::Config, false, 0, 1, "speed.enabled", "",
   "speed gain loop (eq. 12) on; off: lambda_v = 1", BF_INT(p.cell.speed_gain.enabled, bool)},
  {0x2141, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.001), q(1000), "speed.v_base_mm_s", "mm/s",
   "nominal correction speed along the belt normal", BF_Q16(p.cell.speed_gain.v_base_mm_s)},
  {0x2142, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "speed.abs_e.points", "N",
   "lambda_v map |e| domain: base points, first 0, strictly increasing", BF_AXIS(p.cell.speed_gain.abs_e)},
  {0x2143, 1, 7, PType::Q16, Access::Rw, Source::Config, false, q(1), q(10), "speed.lambda_v", "1",
   "lambda_v singletons for the |e| terms", BF_Q16(p.cell.speed_gain.lambda_v[i])},
  {0x2150, 0, 0, PType::Bool, Access::Rw, Source::Config, false, 0, 1, "control.stiffness_estimation", "",
   "online contact stiffness estimate (dF/dz when the excitation is large enough) scheduling Kp, Ki, Kd by cell.contact_stiffness_n_per_mm / L_est; off: the gains as designed", BF_INT(p.cell.stiffness.enabled, bool)},
  {0x2151, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.01), q(127), "control.stiffness_min_n_per_mm", "N/mm",
   "lower clamp of every stiffness sample and of the estimate", BF_Q16(p.cell.stiffness.min_n_per_mm)},
  {0x2152, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.01), q(127), "control.stiffness_max_n_per_mm", "N/mm",
   "upper clamp of every stiffness sample and of the estimate", BF_Q16(p.cell.stiffness.max_n_per_mm)},
  {0x2153, 0, 0, PType::U8, Access::Rw, Source::Config, false, 1, 30, "control.stiffness_window_cycles", "cycles",
   "dF and dz are taken over this many cycles", BF_INT(p.cell.stiffness.window_cycles, std::uint8_t)},
  {0x2154, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, 30, "control.stiffness_lag_cycles", "cycles",
   "the force answers a correction this many cycles later (transport delay + robot and sensing lags)", BF_INT(p.cell.stiffness.lag_cycles, std::uint8_t)},
  {0x2155, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.004), q(10), "control.stiffness_min_dz_mm", "mm",
   "a sample needs at least this much commanded motion over the window ...", BF_Q16(p.cell.stiffness.min_dz_mm)},
  {0x2156, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.01), q(100), "control.stiffness_min_df_n", "N",
   "... and at least this force change, with the same sign", BF_Q16(p.cell.stiffness.min_df_n)},
  {0x2157, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.001), q(1), "control.stiffness_alpha", "1",
   "low-pass weight of an accepted sample (the first is taken whole)", BF_Q16(p.cell.stiffness.alpha)},
  {0x2158, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "control.stiffness_min_force_n", "N",
   "both ends of the window must be in contact (force at least this)", BF_Q16(p.cell.stiffness.min_force_n)},
  {0x2159, 0, 0, PType::Bool, Access::Rw, Source::Config, false, 0, 1, "control.stiffness_raise_gains", "",
   "the schedule also raises the gains on a contact softer than cell.contact_stiffness_n_per_mm; off: it only lowers them on a stiffer one (first contact at a blade's edge reads soft)", BF_INT(p.cell.stiffness.raise_gains, bool)},
  {0x215A, 0, 0, PType::Bool, Access::Rw, Source::Config, false, 0, 1, "control.stiffness_rise_in_force", "",
   "in steady FORCE a sample reading stiffer than the estimate still counts (the full patch after a first contact at the edge); off: the estimate learns only while the reference ramps", BF_INT(p.cell.stiffness.rise_in_force, bool)},
  {0x215B, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(100), "control.stiffness_ring_error_n", "N",
   "ringing watch: a sign change of an error beyond this counts", BF_Q16(p.cell.stiffness.ring_error_n)},
  {0x215C, 0, 0, PType::U8, Access::Rw, Source::Config, false, 1, 255, "control.stiffness_ring_step", "",
   "ringing watch: added to its counter per counted sign change (the counter falls by 1 per cycle)", BF_INT(p.cell.stiffness.ring_step, std::uint8_t)},
  {0x215D, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, 255, "control.stiffness_ring_limit", "",
   "ringing watch fires above this count: the stiffness estimate rises by ring_raise, the gains cool; 0: off", BF_INT(p.cell.stiffness.ring_limit, std::uint8_t)},
  {0x215E, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(1), q(4), "control.stiffness_ring_raise", "1",
   "ringing watch: factor on the stiffness estimate per firing", BF_Q16(p.cell.stiffness.ring_raise)},
  {0x2160, 0, 0, PType::Bool, Access::Rw, Source::Config, false, 0, 1, "control.pass_learning", "",
   "learned feedforward along repeated passes (iterative learning from the previous passes' corrections, from the reference ramp's end); forgotten on a fault in FORCE, a new F_ref, cmd.forget_path or a change of these rows", BF_INT(p.cell.pass_learning.enabled, bool)},
  {0x2161, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1), "control.pass_learning_gain", "1",
   "share of a pass's remaining correction added to what is learnt", BF_Q16(p.cell.pass_learning.gain)},
  {0x2162, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, 63, "control.pass_learning_lead_cycles", "cycles",
   "the feedforward leads the learnt correction by this many cycles (transport delay + robot and sensing lags)", BF_INT(p.cell.pass_learning.lead_cycles, std::uint8_t)},
  {0x2163, 0, 0, PType::U8, Access::Rw, Source::Config, false, 1, 64, "control.pass_learning_bin_cycles", "cycles",
   "cycles per learnt point (1024 points: at 4 cycles of 4 ms, 16.4 s from first contact)", BF_INT(p.cell.pass_learning.bin_cycles, std::uint8_t)},
  {0x2164, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.001), q(5), "control.pass_learning_limit_mm", "mm",
   "bound of the learnt feedforward position", BF_Q16(p.cell.pass_learning.limit_mm)},

  // ---- cell (firmware/app) ----
  {0x2200, 0, 0, PType::Q16, Access::Rw, Source::Config, true, q(0), q(1000), "cell.f_ref_n", "N",
   "reference contact force F_rc; live: the cell ramps to a new value at f_ref_ramp", BF_Q16(p.cell.f_ref_n)},
  {0x2201, 0, 0, PType::Q16, Access::Rw, Source::Config, true, q(0.001), q(10000), "cell.f_ref_ramp_n_per_s", "N/s",
   "rate at which the reference is reached and changed", BF_Q16(p.cell.f_ref_ramp_n_per_s)},
  {0x2202, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "cell.working_range_min_n", "N",
   "lowest accepted F_ref", BF_Q16(p.cell.working_range_min_n)},
  {0x2203, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "cell.working_range_max_n", "N",
   "highest accepted F_ref (below force_limit)", BF_Q16(p.cell.working_range_max_n)},
  {0x2204, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "cell.contact_threshold_n", "N",
   "APPROACH -> FORCE when the normal force exceeds this", BF_Q16(p.cell.contact_threshold_n)},
  {0x2205, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.001), q(1000), "cell.approach_speed_mm_s", "mm/s",
   "approach speed toward the belt", BF_Q16(p.cell.approach_speed_mm_s)},
  {0x2206, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.001), q(1000), "cell.retract_speed_mm_s", "mm/s",
   "retract speed away from the belt (also the fault reaction)", BF_Q16(p.cell.retract_speed_mm_s)},
  {0x2207, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "cell.retract_clear_force_n", "N",
   "RETRACT ends once the force is below this ...", BF_Q16(p.cell.retract_clear_force_n)},
  {0x2208, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "cell.retract_clear_distance_mm", "mm",
   "... and the robot has backed off this far since", BF_Q16(p.cell.retract_clear_distance_mm)},
  {0x2209, 0, 0, PType::U16, Access::Rw, Source::Config, false, 1, 65535, "cell.contact_lost_cycles", "cycles",
   "FORCE: below the contact threshold this many cycles counts ContactLost", BF_INT(p.cell.contact_lost_cycles, std::uint16_t)},
  {0x2210, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(2000), "limits.force_limit_n", "N",
   "|normal force| above this: ForceAboveLimit (retract)", BF_Q16(p.cell.force_limit_n)},
  {0x2211, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(100), "limits.max_step_mm", "mm",
   "per-cycle translation increment limit (each axis)", BF_Q16(p.cell.max_step_mm)},
  {0x2212, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(100), "limits.max_step_deg", "deg",
   "per-cycle rotation increment limit (each axis)", BF_Q16(p.cell.max_step_deg)},
  {0x2213, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "limits.max_total_mm", "mm",
   "total translation correction (the robot's POSCORR envelope)", BF_Q16(p.cell.max_total_mm)},
  {0x2214, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(180), "limits.max_total_deg", "deg",
   "total rotation correction", BF_Q16(p.cell.max_total_deg)},
  {0x2215, 0, 0, PType::U32, Access::Rw, Source::Config, false, 1, 1000000, "limits.force_max_age_us", "us",
   "a force sample older than this is not used", BF_INT(p.cell.force_max_age_us, std::uint32_t)},
  {0x2216, 0, 0, PType::U32, Access::Rw, Source::Config, false, 1, 10000000, "limits.sensor_timeout_us", "us",
   "no valid sample for this long: SensorTimeout (retract)", BF_INT(p.cell.sensor_timeout_us, std::uint32_t)},
  {0x2217, 0, 0, PType::U16, Access::Rw, Source::Config, false, 1, 1000, "limits.rsi_missing_limit_cycles", "cycles",
   "no RSI packet for this many cycles: RsiPacketsMissing", BF_INT(p.cell.rsi_missing_limit_cycles, std::uint16_t)},
  {0x2218, 0, 0, PType::U16, Access::Rw, Source::Config, false, 0, 65535, "limits.rsi_late_limit", "packets",
   "robot's Delay counter rising by more than this: RsiLate", BF_INT(p.cell.rsi_late_limit, std::uint16_t)},
  {0x2219, 0, 0, PType::U32, Access::Rw, Source::Config, false, 1, 100000, "limits.step_budget_us", "us",
   "one cell step slower than this counts LoopOverrun", BF_INT(p.cell.step_budget_us, std::uint32_t)},
  {0x2220, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, 0x3F, "cell.selection_mask", "bits",
   "selection matrix S = diag(bit 0 X_T .. bit 5 C_T): exactly one of X_T, Y_T, Z_T; the paper: 0x04 (Z_T)",
   [](const ParamSet& p, std::uint8_t) -> std::int64_t { return detail::selection_mask(p.cell); },
   [](ParamSet& p, std::uint8_t, std::int64_t v) -> Check {
     for (std::size_t k = 0; k < app::kAxes; ++k) p.cell.selection[k] = static_cast<std::uint8_t>((v >> k) & 1);
     return Check::Ok;
   }},
  {0x2221, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, 2, "cell.correction_frame", "",
   "frame of the robot's RKorr: 0 BASE, 1 TOOL, 2 belt frame", BF_INT(p.cell.correction_frame, app::CorrectionFrame)},
  {0x2222, 0, 0, PType::U32, Access::Rw, Source::Config, false, 4000, 12000, "cell.cycle_us", "us",
   "RSI cycle: 4000 (IPO_FAST) or 12000 (IPO); also the controller's tc",
   [](const ParamSet& p, std::uint8_t) -> std::int64_t { return p.cell.cycle_us; },
   [](ParamSet& p, std::uint8_t, std::int64_t v) -> Check {
     if (v != 4000 && v != 12000) return Check::Invalid;
     p.cell.cycle_us = p.cell.pid.tc_us = p.cell.speed_gain.tc_us = static_cast<std::uint32_t>(v);
     return Check::Ok;
   }},
  {0x2223, 0, 0, PType::I8, Access::Rw, Source::Config, false, -1, 1, "cell.press_direction", "",
   "+1 or -1: moving this way along the force axis presses harder", 
   [](const ParamSet& p, std::uint8_t) -> std::int64_t { return p.cell.press_direction; },
   [](ParamSet& p, std::uint8_t, std::int64_t v) -> Check {
     if (v == 0) return Check::Invalid;
     p.cell.press_direction = static_cast<std::int8_t>(v);
     return Check::Ok;
   }},
  {0x2230, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0.001), q(10000), "cell.contact_stiffness_n_per_mm", "N/mm",
   "contact stiffness L_p of wheel + belt the gains are designed for: the eq. 21 and delay-aware stability checks, and the nominal of control.stiffness_estimation", BF_Q16(p.cell.contact_stiffness_n_per_mm)},
  {0x2231, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(0.99), "cell.stability_margin", "1",
   "required margin: K_eff * L_p <= 2 (1 - margin) (eq. 21), and the largest gains times 1 / (1 - margin) still stable on the delayed loop", BF_Q16(p.cell.stability_margin)},
  {0x2232, 0, 0, PType::U8, Access::Rw, Source::Config, false, 1, 8, "cell.delay_cycles", "cycles",
   "RSI transport delay for the delay-aware stability margin (the reply to cycle k moves the robot from k+1 on: 1)", BF_INT(p.cell.delay_cycles, std::uint8_t)},
  {0x2233, 0, 0, PType::U32, Access::Rw, Source::Config, false, 0, 1000000, "cell.robot_lag_us", "us",
   "robot position-loop time constant T_s for the delay-aware stability margin", BF_INT(p.cell.robot_lag_us, std::uint32_t)},
  {0x2234, 0, 0, PType::U32, Access::Rw, Source::Config, false, 0, 1000000, "cell.sensing_lag_us", "us",
   "sensing time constant T_d (poll, filter, compensation) for the delay-aware stability margin", BF_INT(p.cell.sensing_lag_us, std::uint32_t)},

  // ---- gravity compensation and belt frame (firmware/sensing, eqs. 1-3) ----
  {0x2300, 1, 6, PType::Q16, Access::Rw, Source::Config, false, q(-10000), q(10000), "gravity.zero", "N (1-3), N*m (4-6)",
   "S_F_zero: sensor zero drift + preload Fx, Fy, Fz, Tx, Ty, Tz (sensor frame)", BF_Q16(p.cell.gravity.zero[i])},
  {0x2301, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(0), q(1000), "gravity.weight_n", "N",
   "g: weight of everything beyond the sensor", BF_Q16(p.cell.gravity.weight_n)},
  {0x2302, 1, 3, PType::Q16, Access::Rw, Source::Config, false, q(-1000), q(1000), "gravity.cog_mm", "mm",
   "(x, y, z): the tool's centre of gravity in the sensor frame", BF_Q16(p.cell.gravity.cog_mm[i])},
  {0x2303, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(-179.99998), q(180), "gravity.base_tilt_x_deg", "deg",
   "phi: robot base rotation about X relative to gravity", BF_Q16(p.cell.gravity.base_tilt_x_deg)},
  {0x2304, 0, 0, PType::Q16, Access::Rw, Source::Config, false, q(-90), q(90), "gravity.base_tilt_y_deg", "deg",
   "varphi: then about Y", BF_Q16(p.cell.gravity.base_tilt_y_deg)},
  {0x2305, 1, 3, PType::Q16, Access::Rw, Source::Config, false, q(-360), q(360), "gravity.sensor_abc_deg", "deg",
   "R_fs as KUKA A, B, C: the sensor frame in the flange frame", BF_Q16(p.cell.gravity.sensor_abc_deg[i])},
  {0x2306, 1, 3, PType::Q16, Access::Rw, Source::Config, false, q(-360), q(360), "belt.abc_deg", "deg",
   "R1 as KUKA A, B, C: the taught belt frame in the robot base frame", BF_Q16(p.cell.gravity.belt_abc_deg[i])},

  // ---- force sensor: ATI NETCANOEM driver (firmware/sensing/ati_driver.hpp) ----
  {0x2400, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, 0x7F, "sensor.base_id", "",
   "NETCANOEM base ID: the sensor uses CAN IDs base*16 .. base*16+15 (factory 0x20: 0x200-0x20F); must not overlap this node's COB-IDs",
   BF_INT(p.cell.ati.base_id, std::uint8_t)},
  {0x2401, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, 15, "sensor.baud_code", "",
   "bit rate the bus runs at, 2 Mbit/s / (code + 1): 1 = 1 Mbit/s, 3 = 500k, 7 = 250k; bounds the poll period", BF_INT(p.cell.ati.baud_code, std::uint8_t)},
  {0x2402, 0, 0, PType::U8, Access::Rw, Source::Config, false, 0, 15, "sensor.calibration_slot", "",
   "active calibration selected at start-up", BF_INT(p.cell.ati.calibration_slot, std::uint8_t)},
  {0x2403, 0, 0, PType::U32, Access::Rw, Source::Config, false, 1000, 1000000000, "sensor.poll_period_ns", "ns",
   "SG data request period (1,000,000 = 1 kHz); at least one sample's bus time", BF_INT(p.cell.ati.poll_period_ns, std::uint32_t)},
  {0x2404, 0, 0, PType::U32, Access::Rw, Source::Config, false, 1, 1000000000, "sensor.response_timeout_ns", "ns",
   "answer timeout per request", BF_INT(p.cell.ati.response_timeout_ns, std::uint32_t)},
  {0x2405, 0, 0, PType::U8, Access::Rw, Source::Config, false, 1, 255, "sensor.startup_attempts", "",
   "attempts per start-up request before SensorStartupFailed", BF_INT(p.cell.ati.startup_attempts, std::uint8_t)},
  {0x2406, 0, 0, PType::U16, Access::Rw, Source::Config, false, 1, 65535, "sensor.lost_after", "requests",
   "consecutive SG requests without a complete answer before the sensor counts as lost", BF_INT(p.cell.ati.lost_after, std::uint16_t)},
  {0x2407, 0, 0, PType::U32, Access::Rw, Source::Config, false, 0, 100000000, "sensor.stuck_samples", "samples",
   "identical raw gages for this many samples: SensorStuck (0 disables)", BF_INT(p.cell.ati.stuck_samples, std::uint32_t)},
  {0x2408, 0, 0, PType::U32, Access::Rw, Source::Config, false, 1, 3600000, "sensor.restart_interval_ms", "ms",
   "start-up retry interval after a failure or loss",
   [](const ParamSet& p, std::uint8_t) -> std::int64_t { return static_cast<std::int64_t>(p.cell.ati.restart_interval_ns / 1000000u); },
   [](ParamSet& p, std::uint8_t, std::int64_t v) -> Check {
     p.cell.ati.restart_interval_ns = static_cast<std::uint64_t>(v) * 1000000u;
     return Check::Ok;
   }},
  {0x2409, 1, 2, PType::U8, Access::Rw, Source::Config, false, 1, 6, "sensor.units_before_3_7", "",
   "unit codes of a board too old to report them (firmware < 3.7): force (2 = N), torque (3 = N*m)",
   BF_INT(i == 0 ? p.cell.ati.units_before_3_7.force : p.cell.ati.units_before_3_7.torque, std::uint8_t)},
  {0x240A, 0, 0, PType::U32, Access::Rw, Source::Config, false, 1, 65536, "sensor.tare_samples", "samples",
   "samples averaged by the tare command (bias capture)", BF_INT(p.cell.ati.bias.samples, std::uint32_t)},

  // ---- RSI link (firmware/rsi/rsi_link.hpp) ----
  {0x2500, 0, 0, PType::U32, Access::Rw, Source::Config, false, 0, 0xFFFFFFFF, "rsi.robot_ipv4", "ipv4",
   "the robot controller's address (packets from any other are refused: RsiWrongPeer); 0.0.0.0 accepts nobody",
   BF_INT(p.cell.rsi.robot.ipv4, std::uint32_t)},
  {0x2501, 0, 0, PType::U16, Access::Rw, Source::Config, false, 0, 65535, "rsi.robot_port", "",
   "the robot's source UDP port, 0 = any", BF_INT(p.cell.rsi.robot.port, std::uint16_t)},
  {0x2502, 0, 0, PType::Bool, Access::Rw, Source::Config, false, 0, 1, "rsi.send_ak", "",
   "also send <AK> (the robot's RECEIVE section has AK.A1..A6)", BF_INT(p.cell.rsi.send_ak, bool)},
  {0x2503, 0, 0, PType::Str, Access::Rw, Source::Config, false, 1, 31, "rsi.sen_type", "",
   "SENTYPE of the robot's RSI config (the <Sen Type=...> of every reply): 1-31 letters, digits, '_' or '-'",
   nullptr, nullptr, "",
   [](const ParamSet& p) -> std::string_view { return p.cell.rsi.sen_type.view(); },
   [](ParamSet& p, std::string_view v) -> Check { return p.cell.rsi.sen_type.set(v) ? Check::Ok : Check::Invalid; }},
  // The session detector (firmware/rsi/rsi_session.hpp); cycle_us is the cell's cycle.
  {0x2504, 0, 0, PType::U32, Access::Rw, Source::Config, false, 1, 1000000, "rsi.session_gap_cycles", "cycles",
   "a new RSI session after a silence of more than this many cycles; keep it at least the robot's RSI Timeout; not below limits.rsi_missing_limit_cycles",
   BF_INT(p.cell.rsi.session.gap_cycles, std::uint32_t)},
  {0x2505, 0, 0, PType::U32, Access::Rw, Source::Config, false, 1, 1000000, "rsi.session_jump_cycles", "cycles",
   "a new RSI session when IPOC advances by more than this many cycles; keep it at least the robot's RSI Timeout; not below limits.rsi_missing_limit_cycles",
   BF_INT(p.cell.rsi.session.jump_cycles, std::uint32_t)},
  {0x2506, 0, 0, PType::Bool, Access::Rw, Source::Config, false, 0, 1, "rsi.session_use_ipoc", "",
   "tell sessions by IPOC too (IPOC fell or jumped; assumes IPOC counts the controller's ms); 0 = silence and source port only",
   BF_INT(p.cell.rsi.session.use_ipoc, bool)},
  // Commands from the robot program (firmware/rsi/robot_command.hpp, docs/rsi.md).
  {0x2507, 0, 0, PType::Bool, Access::Rw, Source::Config, true, 0, 1, "rsi.commands_enabled", "",
   "take the robot program's BfCmd commands (approach, retract, reset, F_ref) from its RSI packets; 0 = refused and counted (fault 210); live: the PLC can switch it off mid-pass",
   BF_INT(p.cell.robot_commands_enabled, bool)},

  // ---- this node ----
  {0x2F00, 0, 0, PType::U8, Access::Rw, Source::Config, false, 1, 255, "canopen.node_id", "",
   "CANopen node ID 1-127, or 255 = none (LSS only); takes effect at the next NMT reset (communication) once saved or still active; LSS configures the same value", BF_INT(p.canopen.node_id, std::uint8_t)},

  // ---- telemetry (read-only; TPDO1/TPDO2 carry them) ----
  {0x3000, 0, 0, PType::Q16, Access::Ro, Source::Device, false, q(-32768), kQMax, "telemetry.force_n", "N",
   "compensated normal contact force F_n", nullptr, nullptr, "0"},
  {0x3001, 0, 0, PType::Q16, Access::Ro, Source::Device, false, q(-32768), kQMax, "telemetry.correction_mm", "mm",
   "accumulated correction along the force axis", nullptr, nullptr, "0"},
  {0x3002, 0, 0, PType::U8, Access::Ro, Source::Device, false, 0, 4, "telemetry.cell_state", "",
   "0 IDLE, 1 APPROACH, 2 FORCE, 3 RETRACT, 4 FAULT", nullptr, nullptr, "0"},
  {0x3003, 0, 0, PType::U16, Access::Ro, Source::Device, false, 0, 65535, "telemetry.fault", "",
   "latched fault number (faults.hpp), 0 none", nullptr, nullptr, "0"},
  {0x3004, 0, 0, PType::U16, Access::Ro, Source::Device, false, 0, 65535, "telemetry.loop_us", "us",
   "duration of the last control step", nullptr, nullptr, "0"},
  {0x3005, 0, 0, PType::U16, Access::Ro, Source::Device, false, 0, 65535, "telemetry.loop_max_us", "us",
   "longest control step since boot", nullptr, nullptr, "0"},
  {0x3006, 0, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "telemetry.overruns", "",
   "control steps that overran their budget (LoopOverrun count)", nullptr, nullptr, "0"},
  {0x3007, 0, 0, PType::Q16, Access::Ro, Source::Device, false, q(-32768), kQMax, "telemetry.f_ref_now_n", "N",
   "ramped reference force in use this cycle", nullptr, nullptr, "0"},
  {0x3008, 0, 0, PType::U16, Access::Ro, Source::Device, false, 0, 65535, "telemetry.last_refusal", "",
   "fault number of the last refused parameter write (401 invalid, 304 unstable, 303 reference, 404 locked), 0 none", nullptr, nullptr, "0"},
  {0x3009, 0, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "telemetry.robot_commands", "",
   "robot program commands (RSI BfCmd) carried out since boot", nullptr, nullptr, "0"},
  {0x300A, 0, 0, PType::U32, Access::Ro, Source::Device, false, 0, 0xFFFFFFFF, "telemetry.robot_commands_refused", "",
   "robot program commands refused (rsi.commands_enabled off, state, F_ref; fault 210) or malformed (fault 209) since boot", nullptr, nullptr, "0"},
  {0x300B, 0, 0, PType::U16, Access::Ro, Source::Device, false, 0, 65535, "telemetry.passes_learnt", "",
   "passes the learnt feedforward holds (control.pass_learning); 0: none, the next pass only learns", nullptr, nullptr, "0"},
};
// clang-format on

#undef BF_Q16
#undef BF_INT
#undef BF_AXIS
#undef BF_PDO_TYPE
#undef BF_RPDO_COB
#undef BF_RULES

inline constexpr std::span<const ParamDef> kParamTable{kParamRows};

// Identity constants the device serves (0x1008-0x100A, 0x1018); the same strings go into the EDS.
inline constexpr std::string_view kDeviceName = "beltforce";
// BF_VERSION: the project version of the top-level CMakeLists.txt (cmake/BuildId.cmake), the one place.
inline constexpr std::string_view kSoftwareVersion = BF_VERSION;
inline constexpr std::uint32_t kProductCode = 0x42460001;
// 0x1018:1. A vendor ID is assigned by CiA on registration (a paid membership); this project has
// none, so 0 ("no vendor ID"). LSS matches it like any other field: two beltforce devices differ
// only by their serial.
inline constexpr std::uint32_t kVendorId = 0;

// Signatures of CiA 301 0x1010 / 0x1011 and our 0x2000 unlock (ASCII, little-endian).
inline constexpr std::uint32_t kSaveSignature = 0x65766173;     // "save"
inline constexpr std::uint32_t kLoadSignature = 0x64616F6C;     // "load"
inline constexpr std::uint32_t kUnlockSignature = 0x6B6C6E75;   // "unlk"

// Finds the row holding (index, sub), or nullptr. *element receives the 0-based array element.
constexpr const ParamDef* find_row(std::uint16_t index, std::uint8_t sub, std::uint8_t* element = nullptr) {
  for (const auto& r : kParamTable) {
    if (r.index != index) continue;
    const unsigned n = r.count == 0 ? 1u : r.count;
    if (sub >= r.sub && sub < r.sub + n) {
      if (element != nullptr) *element = static_cast<std::uint8_t>(sub - r.sub);
      return &r;
    }
  }
  return nullptr;
}

// Whether any row has this index; and the highest sub-index its rows cover (for the implicit sub 0).
constexpr bool index_exists(std::uint16_t index) {
  for (const auto& r : kParamTable)
    if (r.index == index) return true;
  return false;
}
constexpr std::uint8_t highest_sub(std::uint16_t index) {
  unsigned h = 0;
  for (const auto& r : kParamTable)
    if (r.index == index) {
      const unsigned last = r.sub + (r.count == 0 ? 0u : r.count - 1u);
      if (last > h) h = last;
    }
  return static_cast<std::uint8_t>(h);
}
// True when the object has an implicit sub-index 0 (its rows start above 0).
constexpr bool implicit_sub0(std::uint16_t index) {
  for (const auto& r : kParamTable)
    if (r.index == index && r.sub == 0) return false;
  return index_exists(index);
}

// Number of stored scalar values (Config rows), for the record size.
constexpr std::size_t stored_value_count() {
  std::size_t n = 0;
  for (const auto& r : kParamTable)
    if (r.source == Source::Config) n += stored_entries(r);
  return n;
}

// Table sanity, checked at compile time: sorted by (index, sub), no overlaps, Config rows have a
// getter, defaults inside their own ranges.
constexpr bool table_consistent() {
  const ParamSet d = default_param_set();
  for (std::size_t k = 0; k < kParamTable.size(); ++k) {
    const auto& r = kParamTable[k];
    if (r.min > r.max) return false;
    if (k > 0) {
      const auto& prev = kParamTable[k - 1];
      const unsigned prev_last = prev.sub + (prev.count == 0 ? 0u : prev.count - 1u);
      if (prev.index > r.index || (prev.index == r.index && prev_last >= r.sub)) return false;
    }
    if (r.source == Source::Config && r.type == PType::Str) {
      const std::string_view v = r.sget(d);
      if (v.size() < static_cast<std::size_t>(r.min) || v.size() > static_cast<std::size_t>(r.max)) return false;
    } else if (r.source == Source::Config) {
      // (No `r.get == nullptr` test here: GCC's -fsanitize=undefined makes comparing a lambda's
      // function pointer non-constant. Calling a null getter below fails the build just as well;
      // the setters are checked at run time in param_table_test.cpp.)
      const unsigned n = r.count == 0 ? 1u : r.count;
      for (unsigned e = 0; e < n; ++e) {
        const std::int64_t v = r.get(d, static_cast<std::uint8_t>(e));
        if (v < r.min || v > r.max) return false;
      }
    }
  }
  return true;
}
static_assert(table_consistent(), "parameter table: unsorted, overlapping, unbound, or a default outside its range");

}  // namespace bf::params
