// The parameter table against the configuration it describes: defaults come from the default
// config objects, every row reads back what it writes, names are unique, the default set passes
// the cross-field rules, and the access helpers refuse with the right abort code.
#include <cstdint>
#include <string>
#include <string_view>

#include "firmware/control/defaults.hpp"
#include "firmware/app/cell_config_check.hpp"
#include "firmware/control/loop_margin.hpp"
#include "firmware/control/stability.hpp"
#include "firmware/params/param_access.hpp"
#include "firmware/params/param_rules.hpp"
#include "firmware/params/param_table.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::params;
using canopen::Abort;

namespace {
ParamSet g_active, g_scratch;  // static storage: a ParamSet is ~1 KiB, keep it off the target stack

std::int64_t get(std::uint16_t index, std::uint8_t sub) {
  std::uint8_t e = 0;
  const ParamDef* r = find_row(index, sub, &e);
  return r->get(g_active, e);
}
WriteResult set(std::uint16_t index, std::uint8_t sub, std::int64_t v) {
  std::uint8_t e = 0;
  const ParamDef* r = find_row(index, sub, &e);
  return write_config_value(g_active, g_scratch, *r, e, v);
}
}  // namespace

TEST_GROUP(ParamTable) {
  void setup() override { g_active = default_param_set(); }
};

TEST(ParamTable, DefaultsAreTheDefaultConfigObjects) {
  const auto pid = control::default_fuzzy_pid_config();
  const auto sg = control::default_speed_gain_config();
  const auto cell = app::default_cell_config();
  LONGS_EQUAL(pid.base.kp.raw(), get(0x2100, 0));
  LONGS_EQUAL(pid.base.ki.raw(), get(0x2101, 0));
  LONGS_EQUAL(pid.base.kd.raw(), get(0x2102, 0));
  LONGS_EQUAL(pid.delta_on.raw(), get(0x2104, 0));
  for (std::uint8_t i = 0; i < 7; ++i) {
    LONGS_EQUAL(pid.fc2_ec.points[i].raw(), get(0x2113, static_cast<std::uint8_t>(i + 1)));
    LONGS_EQUAL(pid.lambda_p.singletons[i].raw(), get(0x2123, static_cast<std::uint8_t>(i + 1)));
    LONGS_EQUAL(sg.lambda_v[i].raw(), get(0x2143, static_cast<std::uint8_t>(i + 1)));
  }
  // Rule base 0x2131 (dKi), entry 7*e + ec.
  for (std::uint8_t e = 0; e < 7; ++e)
    for (std::uint8_t c = 0; c < 7; ++c) LONGS_EQUAL(pid.dki.rules[e][c], get(0x2131, static_cast<std::uint8_t>(1 + 7 * e + c)));
  LONGS_EQUAL(cell.f_ref_n.raw(), get(0x2200, 0));
  LONGS_EQUAL(0x04, get(0x2220, 0));  // S = diag(0,0,1,0,0,0)
  LONGS_EQUAL(cell.cycle_us, get(0x2222, 0));
  LONGS_EQUAL(Fault::None, validate(default_param_set()));
}

TEST(ParamTable, NamesUniqueAndRowsAddressable) {
  for (std::size_t a = 0; a < kParamTable.size(); ++a) {
    for (std::size_t b = a + 1; b < kParamTable.size(); ++b) CHECK_FALSE(kParamTable[a].name == kParamTable[b].name);
    const auto& r = kParamTable[a];
    if (r.source == Source::Config && r.type == PType::Str) {
      CHECK_TEXT(r.sget != nullptr && (r.access == Access::Ro || r.sset != nullptr), r.name.data());
    } else if (r.source == Source::Config) {
      CHECK_TEXT(r.get != nullptr, r.name.data());
      CHECK_TEXT(r.access == Access::Ro || r.set != nullptr, r.name.data());
    } else {
      CHECK_TEXT(r.get == nullptr && r.set == nullptr, r.name.data());
    }
    const unsigned n = r.count == 0 ? 1u : r.count;
    for (unsigned e = 0; e < n; ++e) {
      std::uint8_t el = 0xFF;
      POINTERS_EQUAL(&r, find_row(r.index, static_cast<std::uint8_t>(r.sub + e), &el));
      LONGS_EQUAL(e, el);
    }
  }
  POINTERS_EQUAL(nullptr, find_row(0x2110, 8));  // one past the 7 base points
  POINTERS_EQUAL(nullptr, find_row(0x1234, 0));
  CHECK_TRUE(implicit_sub0(0x2110));
  LONGS_EQUAL(7, highest_sub(0x2110));
  LONGS_EQUAL(5, highest_sub(0x1800));
  CHECK_FALSE(implicit_sub0(0x1003));  // 0x1003 has its own sub 0 (number of errors)
}

// Writing each Config entry's own default back is accepted and changes nothing; a read returns
// what a successful write stored (round trip through the wire encoding too).
TEST(ParamTable, EveryConfigRowRoundTrips) {
  for (const auto& r : kParamTable) {
    if (r.source != Source::Config || r.type == PType::Str) continue;
    const unsigned n = r.count == 0 ? 1u : r.count;
    for (unsigned e = 0; e < n; ++e) {
      const auto el = static_cast<std::uint8_t>(e);
      const std::int64_t v = r.get(g_active, el);
      std::uint8_t bytes[4] = {};
      encode_value(r.type, v, std::span<std::uint8_t>(bytes, type_size(r.type)));
      LONGS_EQUAL(v, decode_value(r.type, std::span<const std::uint8_t>(bytes, type_size(r.type))));
      const WriteResult w = write_config(g_active, g_scratch, r, el, std::span<const std::uint8_t>(bytes, type_size(r.type)));
      LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(w.abort));
      LONGS_EQUAL(v, r.get(g_active, el));
    }
  }
}

TEST(ParamTable, RangeChecks) {
  const WriteResult hi = set(0x2100, 0, q(10) + 1);
  UNSIGNED_LONGS_EQUAL(0x06090031, static_cast<std::uint32_t>(hi.abort));
  const WriteResult lo = set(0x2209, 0, 0);  // contact_lost_cycles >= 1
  UNSIGNED_LONGS_EQUAL(0x06090032, static_cast<std::uint32_t>(lo.abort));
  UNSIGNED_LONGS_EQUAL(0x06090030, static_cast<std::uint32_t>(set(0x2222, 0, 5000).abort));  // cycle 4000 or 12000 only
  UNSIGNED_LONGS_EQUAL(0x06090030, static_cast<std::uint32_t>(set(0x2223, 0, 0).abort));     // press direction +-1
  LONGS_EQUAL(default_param_set().cell.pid.base.kp.raw(), get(0x2100, 0));
}

TEST(ParamTable, CrossFieldRulesRefuseAndChangeNothing) {
  // delta_off must stay below delta_on (1.5 N).
  WriteResult w = set(0x2105, 0, q(6));
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(w.abort));
  LONGS_EQUAL(Fault::InvalidParameter, w.fault);
  LONGS_EQUAL(default_param_set().cell.pid.delta_off.raw(), get(0x2105, 0));
  // FC1 e base points must stay strictly increasing: p2 (-0.78 N) cannot go above p3 (0 N).
  w = set(0x2110, 3, q(1));
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(w.abort));
  LONGS_EQUAL(default_param_set().cell.pid.fc1_e.points[2].raw(), get(0x2110, 3));
  CHECK_TRUE(control::valid(g_active.cell.pid));  // inverse gaps untouched by the refused write
  // A monotone move is accepted and recomputes the axis.
  w = set(0x2110, 3, q(-1));
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(w.abort));
  CHECK_TRUE(control::valid(g_active.cell.pid));
  // Eq. 21 and the delay-aware margin for the gains in use (control::check_stability and
  // control::check_loop_margin decide; here: the node follows them). Find the stiffest contact the
  // default gains tolerate, then a contact 25 % stiffer is refused (UnstableGains, nothing changed)
  // and one 10 % softer accepted.
  const app::CellConfig& d = default_param_set().cell;
  const auto stable = [&](std::int32_t raw) {
    app::CellConfig c = d;
    c.contact_stiffness_n_per_mm = fx::q16::from_raw(raw);
    return control::check_stability(c.pid, c.contact_stiffness_n_per_mm, c.stability_margin).stable &&
           control::check_loop_margin(c.pid, app::loop_model(c), c.stability_margin).stable;
  };
  // Stable at lo, unstable at hi. (Far softer wheels put the integrator pair within the check's
  // rounding of z = 1, which it refuses: the conservative side, below any real contact wheel.)
  std::int32_t lo = static_cast<std::int32_t>(q(1)), hi = static_cast<std::int32_t>(q(10000));
  CHECK_TRUE(stable(lo));
  CHECK_FALSE(stable(hi));
  while (hi - lo > 1) {
    const std::int32_t mid = lo + (hi - lo) / 2;
    (stable(mid) ? lo : hi) = mid;
  }
  w = set(0x2230, 0, std::int64_t{hi} * 5 / 4);
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(w.abort));
  LONGS_EQUAL(Fault::UnstableGains, w.fault);
  LONGS_EQUAL(d.contact_stiffness_n_per_mm.raw(), get(0x2230, 0));
  w = set(0x2230, 0, std::int64_t{lo} * 9 / 10);
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(w.abort));
  g_active = default_param_set();
  // F_ref outside the working range [0, 30] N.
  w = set(0x2200, 0, q(31));
  LONGS_EQUAL(Fault::ReferenceOutOfRange, w.fault);
  // Selection matrix: two force axes, or a rotational one, are refused.
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(set(0x2220, 0, 0x05).abort));
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(set(0x2220, 0, 0x08).abort));
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(set(0x2220, 0, 0x01).abort));
  LONGS_EQUAL(1, g_active.cell.selection[0]);
  LONGS_EQUAL(0, g_active.cell.selection[2]);
}

// The sensor's 16 IDs (base*16 ..) must avoid NMT/SYNC and this node's COB-IDs (node 0x10 by default).
TEST(ParamTable, SensorIdsMustNotCollideWithThisNode) {
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(set(0x2400, 0, 0x59).abort));  // 0x590 = SDO tx of node 0x10
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(set(0x2400, 0, 0x00).abort));  // 0x000 NMT
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(set(0x2400, 0, 0x19).abort));  // 0x190 TPDO1
  LONGS_EQUAL(0x20, g_active.cell.ati.base_id);
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(set(0x2400, 0, 0x21).abort));
  // The rule itself, for the other COB-IDs of node 0x10 (and the factory base with the last node ID).
  CHECK_TRUE(sensor_ids_clear(0x20, 0x7F));
  CHECK_FALSE(sensor_ids_clear(0x71, 0x10));  // 0x710 heartbeat
  CHECK_FALSE(sensor_ids_clear(0x61, 0x10));  // 0x610 SDO rx
  CHECK_FALSE(sensor_ids_clear(0x09, 0x10));  // 0x090 EMCY
  CHECK_FALSE(sensor_ids_clear(0x08, 0x10));  // 0x080 SYNC
}

// The RSI SENTYPE string: any length 1..31 of letters, digits, '_', '-'; the bytes written are the text.
TEST(ParamTable, StringEntry) {
  const ParamDef* r = find_row(0x2503, 0);
  CHECK(r != nullptr);
  STRCMP_EQUAL("ImFree", std::string(r->sget(g_active)).c_str());
  const std::uint8_t good[] = {'B', 'e', 'l', 't', '_', '2'};
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(write_config(g_active, g_scratch, *r, 0, good).abort));
  STRCMP_EQUAL("Belt_2", std::string(g_active.cell.rsi.sen_type.view()).c_str());
  const std::uint8_t bad[] = {'B', 'a', 'd', ' ', 'x'};
  UNSIGNED_LONGS_EQUAL(0x06090030, static_cast<std::uint32_t>(write_config(g_active, g_scratch, *r, 0, bad).abort));
  std::uint8_t too_long[32];
  for (auto& c : too_long) c = 'a';
  UNSIGNED_LONGS_EQUAL(0x06070012, static_cast<std::uint32_t>(write_config(g_active, g_scratch, *r, 0, too_long).abort));
  STRCMP_EQUAL("Belt_2", std::string(g_active.cell.rsi.sen_type.view()).c_str());
  std::uint8_t out[6] = {};
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(read_config(g_active, *r, 0, out)));
  LONGS_EQUAL('_', out[4]);
}

TEST(ParamTable, CycleSetsControllerPeriodsToo) {
  // At 12 ms (Ki Tc triples) the default gains keep 35 % of delay-aware margin (g_crit 1.54, 2.17
  // at 4 ms): accepted with the default 10 % required, refused once 40 % is asked for.
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(set(0x2231, 0, q(0.4)).abort));
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(set(0x2222, 0, 12000).abort));
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(set(0x2231, 0, q(0.1)).abort));
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(set(0x2222, 0, 12000).abort));
  LONGS_EQUAL(12000, g_active.cell.pid.tc_us);
  LONGS_EQUAL(12000, g_active.cell.speed_gain.tc_us);
}

// The RSI session detector's limits (0x2504-0x2506): defaults from rsi::SessionConfig, written
// into the set the cell and beltforced take, cross-checked against the packets-missing limit.
TEST(ParamTable, SessionDetectorRows) {
  const rsi::SessionConfig d{};
  LONGS_EQUAL(d.gap_cycles, get(0x2504, 0));
  LONGS_EQUAL(d.jump_cycles, get(0x2505, 0));
  LONGS_EQUAL(d.use_ipoc ? 1 : 0, get(0x2506, 0));
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(set(0x2504, 0, 250).abort));
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(set(0x2505, 0, 300).abort));
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(set(0x2506, 0, 0).abort));
  LONGS_EQUAL(250, g_active.cell.rsi.session.gap_cycles);
  LONGS_EQUAL(300, g_active.cell.rsi.session.jump_cycles);
  CHECK_FALSE(g_active.cell.rsi.session.use_ipoc);
  // Out of the row's range: refused, nothing changes.
  CHECK(set(0x2504, 0, 0).abort != Abort::None);
  CHECK(set(0x2505, 0, 1'000'001).abort != Abort::None);
  LONGS_EQUAL(250, g_active.cell.rsi.session.gap_cycles);
  LONGS_EQUAL(300, g_active.cell.rsi.session.jump_cycles);
  // Below the packets-missing limit (5 cycles): the cross-check refuses it (InvalidParameter).
  const long missing = g_active.cell.rsi_missing_limit_cycles;
  WriteResult w = set(0x2504, 0, missing - 1);
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(w.abort));
  LONGS_EQUAL(Fault::InvalidParameter, w.fault);
  w = set(0x2505, 0, missing - 1);
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(w.abort));
  LONGS_EQUAL(static_cast<long>(Abort::None), static_cast<long>(set(0x2504, 0, missing).abort));
  // ... and the missing limit cannot be raised above them afterwards.
  UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(set(0x2217, 0, missing + 1).abort));
}
