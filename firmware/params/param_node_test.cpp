// The CANopen node end to end with hand-written frames (CiA 301): boot-up and heartbeat, NMT,
// SDO access to the table incl. implicit sub-index 0, the write lock (pre-operational / unlock
// key), live vs not-live writes while the cell is correcting, cross-field refusals, store and
// restore signatures, a corrupt store at boot (error register, EMCY, 0x1003), TPDO telemetry,
// commands to the cell, deferred resets, node-ID change.
#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string_view>

#include "firmware/params/param_node.hpp"
#include "firmware/params/param_node_test_port.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::params;
using hal::CanFrame;
using test::frame;

namespace {

using FakePort = test::RecordingPort<>;

struct FakeStore {
  std::array<std::uint8_t, kMaxRecord> bytes{};
  std::size_t len = 0;
  bool fail = false;
  std::int32_t load(std::span<std::uint8_t> out) const {
    if (len > out.size()) return -1;
    for (std::size_t k = 0; k < len; ++k) out[k] = bytes[k];
    return static_cast<std::int32_t>(len);
  }
  hal::IoResult save(std::span<const std::uint8_t> rec) {
    if (fail || rec.size() > bytes.size()) return hal::IoResult::Error;
    for (std::size_t k = 0; k < rec.size(); ++k) bytes[k] = rec[k];
    len = rec.size();
    return hal::IoResult::Ok;
  }
};
static_assert(hal::ParamStore<FakeStore>);

struct FakeCell {
  CellStatus st{};
  bool accept = true;
  app::Command last{};
  int commands = 0;
  bool command(const app::Command& c) {
    last = c;
    ++commands;
    return accept;
  }
  CellStatus status() { return st; }
};
static_assert(CellLink<FakeCell>);

using Node = ParamNode<FakePort, FakeStore, FakeCell>;
static_assert(canopen::ObjectDictionary<Node>);

FakePort g_port;
FakeStore g_store;
FakeCell g_cell;
FaultLog g_log;
std::optional<Node> g_node;  // static storage: the node holds two sets and a record

constexpr std::uint64_t kMs = 1000000;
constexpr std::uint8_t kNode = 0x10;

std::uint32_t le32(const CanFrame& f, std::size_t at) {
  return static_cast<std::uint32_t>(f.data[at] | (f.data[at + 1] << 8) | (f.data[at + 2] << 16)) |
         (static_cast<std::uint32_t>(f.data[at + 3]) << 24);
}

}  // namespace

TEST_GROUP(ParamNode) {
  std::uint64_t now = 0;

  void setup() override {
    g_port = FakePort{};
    g_store = FakeStore{};
    g_cell = FakeCell{};
    g_log = FaultLog{};
    g_cell.st.faults = &g_log;
    g_node.emplace(g_port, g_store, g_cell);
  }
  void teardown() override { g_node.reset(); }

  void boot() { g_node->boot(now); g_node->tick(now); }
  void nmt(std::uint8_t cs, std::uint8_t node = kNode) { CHECK_TRUE(g_node->handle_frame(frame(0x000, {cs, node}), now)); }
  // One SDO request to 0x600+node; returns the response (fails when none came).
  CanFrame sdo(std::initializer_list<std::uint8_t> req, std::uint8_t node = kNode) {
    const std::size_t before = g_port.n;
    CHECK_TRUE(g_node->handle_frame(frame(0x600u + node, req), now));
    // Exactly one response (an EMCY may come with it, e.g. when a store fails).
    std::size_t responses = 0;
    CanFrame r;
    for (std::size_t k = before; k < g_port.n; ++k)
      if (g_port.sent[k].id == 0x580u + node) {
        r = g_port.sent[k];
        ++responses;
      }
    LONGS_EQUAL(1, responses);
    return r;
  }
  // Expedited 4-byte download; returns the abort code (0 = accepted).
  std::uint32_t write32(std::uint16_t index, std::uint8_t sub, std::uint32_t v) {
    const CanFrame r = sdo({0x23, static_cast<std::uint8_t>(index), static_cast<std::uint8_t>(index >> 8), sub,
                            static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                            static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)});
    if (r.data[0] == 0x60) return 0;
    LONGS_EQUAL(0x80, r.data[0]);
    return le32(r, 4);
  }
  std::uint32_t write8(std::uint16_t index, std::uint8_t sub, std::uint8_t v) {
    const CanFrame r = sdo({0x2F, static_cast<std::uint8_t>(index), static_cast<std::uint8_t>(index >> 8), sub, v, 0, 0, 0});
    return r.data[0] == 0x60 ? 0 : le32(r, 4);
  }
  std::uint32_t read(std::uint16_t index, std::uint8_t sub) {
    const CanFrame r = sdo({0x40, static_cast<std::uint8_t>(index), static_cast<std::uint8_t>(index >> 8), sub, 0, 0, 0, 0});
    CHECK((r.data[0] & 0xE3) == 0x43);  // expedited, size indicated
    const unsigned n = 4u - ((r.data[0] >> 2) & 3u);
    std::uint32_t v = 0;
    for (unsigned k = n; k-- > 0;) v = (v << 8) | r.data[4 + k];
    return v;
  }
};

TEST(ParamNode, BootUpHeartbeatAndNmtStates) {
  boot();
  const CanFrame* b = g_port.last(0x710);
  CHECK(b != nullptr);
  LONGS_EQUAL(1, b->dlc);
  LONGS_EQUAL(0x00, b->data[0]);  // boot-up
  now += 999 * kMs;
  g_node->tick(now);
  LONGS_EQUAL(1, g_port.count(0x710));
  now += 1 * kMs;
  g_node->tick(now);
  LONGS_EQUAL(0x7F, g_port.last(0x710)->data[0]);  // pre-operational
  nmt(0x01);
  now += 1000 * kMs;
  g_node->tick(now);
  LONGS_EQUAL(0x05, g_port.last(0x710)->data[0]);
  nmt(0x02, 0);  // stop, broadcast
  now += 1000 * kMs;
  g_node->tick(now);
  LONGS_EQUAL(0x04, g_port.last(0x710)->data[0]);
  // Stopped: SDO requests are not answered.
  const std::size_t before = g_port.n;
  CHECK_TRUE(g_node->handle_frame(frame(0x610, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), now));
  LONGS_EQUAL(before, g_port.n);
  nmt(0x80);
  LONGS_EQUAL(static_cast<int>(canopen::NmtState::PreOperational), static_cast<int>(g_node->nmt_state()));
  // Another node's NMT command and a malformed one are ignored.
  nmt(0x01, 0x11);
  CHECK_TRUE(g_node->handle_frame(frame(0x000, {0x01}), now));
  LONGS_EQUAL(static_cast<int>(canopen::NmtState::PreOperational), static_cast<int>(g_node->nmt_state()));
}

TEST(ParamNode, ReadsTableAndStandardObjects) {
  boot();
  UNSIGNED_LONGS_EQUAL(static_cast<std::uint32_t>(control::default_fuzzy_pid_config().base.kp.raw()), read(0x2100, 0));
  UNSIGNED_LONGS_EQUAL(7, read(0x2110, 0));    // implicit sub 0 of an array
  UNSIGNED_LONGS_EQUAL(4, read(0x1018, 0));    // identity record
  UNSIGNED_LONGS_EQUAL(5, read(0x1800, 0));
  UNSIGNED_LONGS_EQUAL(0x40000190, read(0x1800, 1));  // TPDO1 COB-ID 0x180 + 0x10
  UNSIGNED_LONGS_EQUAL(0x42460001, read(0x1018, 2));
  UNSIGNED_LONGS_EQUAL(0x30010020, read(0x1A00, 2));
  UNSIGNED_LONGS_EQUAL(1000, read(0x1017, 0));
  UNSIGNED_LONGS_EQUAL(0, read(0x1001, 0));
  UNSIGNED_LONGS_EQUAL(0x06090011, le32(sdo({0x40, 0x00, 0x18, 0x03, 0, 0, 0, 0}), 4));  // 0x1800:03 not implemented
  UNSIGNED_LONGS_EQUAL(0x06020000, le32(sdo({0x40, 0x00, 0x77, 0x00, 0, 0, 0, 0}), 4));
  UNSIGNED_LONGS_EQUAL(0x06010001, le32(sdo({0x40, 0x11, 0x20, 0x00, 0, 0, 0, 0}), 4));  // command: write-only
  UNSIGNED_LONGS_EQUAL(0x06010002, write8(0x2110, 0, 3));                                  // sub 0 count: read-only
  // Device name: segmented upload of "beltforce" (9 bytes).
  CanFrame r = sdo({0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0});
  LONGS_EQUAL(0x41, r.data[0]);
  UNSIGNED_LONGS_EQUAL(9, le32(r, 4));
  r = sdo({0x60, 0, 0, 0, 0, 0, 0, 0});
  LONGS_EQUAL(0x00, r.data[0]);
  LONGS_EQUAL('b', r.data[1]);
  r = sdo({0x70, 0, 0, 0, 0, 0, 0, 0});
  LONGS_EQUAL(0x10 | (5 << 1) | 1, r.data[0]);  // 2 bytes, last
  LONGS_EQUAL('c', r.data[1]);
  LONGS_EQUAL('e', r.data[2]);
}

TEST(ParamNode, WriteLockPreOperationalOrUnlockKey) {
  boot();
  const auto kp = static_cast<std::uint32_t>(fx::q16::lit(0.12).raw());
  UNSIGNED_LONGS_EQUAL(0, write32(0x2100, 0, kp));  // pre-operational: allowed
  UNSIGNED_LONGS_EQUAL(kp, read(0x2100, 0));
  nmt(0x01);
  const std::uint32_t gen = g_node->generation();
  UNSIGNED_LONGS_EQUAL(0x08000020, write32(0x2100, 0, static_cast<std::uint32_t>(fx::q16::lit(0.11).raw())));
  LONGS_EQUAL(gen, g_node->generation());
  UNSIGNED_LONGS_EQUAL(404, read(0x3008, 0));  // last refusal: ParameterLocked
  UNSIGNED_LONGS_EQUAL(0, write32(0x2000, 0, 0x12345678));  // wrong key: accepted write, stays locked
  UNSIGNED_LONGS_EQUAL(0x08000020, write32(0x2100, 0, static_cast<std::uint32_t>(fx::q16::lit(0.11).raw())));
  UNSIGNED_LONGS_EQUAL(0, write32(0x2000, 0, kUnlockSignature));
  UNSIGNED_LONGS_EQUAL(0, write32(0x2100, 0, static_cast<std::uint32_t>(fx::q16::lit(0.11).raw())));
  CHECK(g_node->generation() != gen);
  // The unlock expires 60 s after the last write ...
  now += 61000 * kMs;
  UNSIGNED_LONGS_EQUAL(0x08000020, write32(0x2100, 0, kp));
  // ... and ends with any NMT state change.
  UNSIGNED_LONGS_EQUAL(0, write32(0x2000, 0, kUnlockSignature));
  nmt(0x80);
  nmt(0x01);
  UNSIGNED_LONGS_EQUAL(0x08000020, write32(0x2100, 0, kp));
}

TEST(ParamNode, LiveAndNotLiveWhileCorrecting) {
  boot();
  g_cell.st.correcting = true;
  g_cell.st.state = app::CellState::Force;
  UNSIGNED_LONGS_EQUAL(0x08000022, write8(0x2103, 0, 1));  // control.mode is not live
  LONGS_EQUAL(2, static_cast<int>(g_node->params().cell.pid.mode));
  const std::uint32_t gen = g_node->generation();
  UNSIGNED_LONGS_EQUAL(0, write32(0x2200, 0, static_cast<std::uint32_t>(fx::q16::lit(18.0).raw())));  // F_ref is live
  CHECK(g_node->generation() != gen);
  LONGS_EQUAL(fx::q16::lit(18.0).raw(), g_node->params().cell.f_ref_n.raw());
  UNSIGNED_LONGS_EQUAL(0x08000022, write32(0x1010, 1, kSaveSignature));  // no flash writes under a moving robot
}

TEST(ParamNode, RefusedWritesAnswerTheRuleAndChangeNothing) {
  boot();
  UNSIGNED_LONGS_EQUAL(0x06040043, write32(0x2105, 0, static_cast<std::uint32_t>(fx::q16::lit(6.5).raw())));  // delta_off > delta_on
  UNSIGNED_LONGS_EQUAL(401, read(0x3008, 0));
  UNSIGNED_LONGS_EQUAL(0x06040043, write32(0x2200, 0, static_cast<std::uint32_t>(fx::q16::lit(31.0).raw())));  // outside 0..30 N
  UNSIGNED_LONGS_EQUAL(303, read(0x3008, 0));
  UNSIGNED_LONGS_EQUAL(0x06090031, write32(0x2100, 0, static_cast<std::uint32_t>(fx::q16::lit(11.0).raw())));
  UNSIGNED_LONGS_EQUAL(0x06090032, write8(0x2F00, 0, 0));     // node ID 0
  UNSIGNED_LONGS_EQUAL(0x06070012, write32(0x2103, 0, 1));    // 4 bytes into UNSIGNED8
  UNSIGNED_LONGS_EQUAL(0x06090030, write32(0x2222, 0, 8000)); // cycle neither 4 nor 12 ms
  CHECK_TRUE(g_node->params().cell.f_ref_n == app::default_cell_config().f_ref_n);
  LONGS_EQUAL(5, g_node->refused_writes());
}

TEST(ParamNode, StoreRestoreAndResetNode) {
  boot();
  const auto kd = static_cast<std::uint32_t>(fx::q16::lit(0.2).raw());
  UNSIGNED_LONGS_EQUAL(0, write32(0x2102, 0, kd));
  UNSIGNED_LONGS_EQUAL(1, read(0x1010, 1));
  UNSIGNED_LONGS_EQUAL(0x08000020, write32(0x1010, 1, 0x65766174));  // "tave": wrong signature
  LONGS_EQUAL(0, g_store.len);
  UNSIGNED_LONGS_EQUAL(0, write32(0x1010, 1, kSaveSignature));
  CHECK(g_store.len > 0);
  // An unsaved change is lost at reset node; the saved one stays.
  UNSIGNED_LONGS_EQUAL(0, write32(0x2200, 0, static_cast<std::uint32_t>(fx::q16::lit(9.0).raw())));
  nmt(0x81);
  g_node->tick(now);
  LONGS_EQUAL(static_cast<int>(RecordStatus::Ok), static_cast<int>(g_node->last_load().status));
  UNSIGNED_LONGS_EQUAL(kd, read(0x2102, 0));
  CHECK_TRUE(g_node->params().cell.f_ref_n == app::default_cell_config().f_ref_n);
  LONGS_EQUAL(2, g_port.count(0x710));  // a second boot-up message
  // Restore defaults: stored now, active after the next reset.
  UNSIGNED_LONGS_EQUAL(0x08000020, write32(0x1011, 1, kSaveSignature));
  UNSIGNED_LONGS_EQUAL(0, write32(0x1011, 1, kLoadSignature));
  UNSIGNED_LONGS_EQUAL(kd, read(0x2102, 0));
  nmt(0x81);
  g_node->tick(now);
  UNSIGNED_LONGS_EQUAL(static_cast<std::uint32_t>(control::default_fuzzy_pid_config().base.kd.raw()), read(0x2102, 0));
  // A failing store: hardware error, counted, recorded.
  g_store.fail = true;
  UNSIGNED_LONGS_EQUAL(0x06060000, write32(0x1010, 1, kSaveSignature));
  LONGS_EQUAL(1, g_node->store_failures());
  UNSIGNED_LONGS_EQUAL((403u << 16) | 0x6300u, read(0x1003, 1));
}

TEST(ParamNode, CorruptStoreAtBootIsReported) {
  // A good record with one flipped payload bit.
  static ParamSet p = default_param_set();
  p.cell.f_ref_n = fx::q16::lit(9.0);
  const std::size_t n = encode_record(p, 3, g_store.bytes);
  g_store.len = n;
  g_store.bytes[200] ^= 0x04;
  boot();
  CHECK_TRUE(g_node->store_corrupt());
  CHECK_TRUE(g_node->params().cell.f_ref_n == app::default_cell_config().f_ref_n);  // defaults, not a mix
  UNSIGNED_LONGS_EQUAL(0x81, read(0x1001, 0));  // generic + manufacturer
  UNSIGNED_LONGS_EQUAL(1, read(0x1003, 0));
  UNSIGNED_LONGS_EQUAL((402u << 16) | 0x6300u, read(0x1003, 1));
  const CanFrame* e = g_port.last(0x090);  // EMCY 0x80 + node
  CHECK(e != nullptr);
  LONGS_EQUAL(8, e->dlc);
  LONGS_EQUAL(0x00, e->data[0]);
  LONGS_EQUAL(0x63, e->data[1]);
  LONGS_EQUAL(0x81, e->data[2]);
  LONGS_EQUAL(402 & 0xFF, e->data[3]);
  LONGS_EQUAL(402 >> 8, e->data[4]);
  // A successful save clears the condition.
  UNSIGNED_LONGS_EQUAL(0, write32(0x1010, 1, kSaveSignature));
  UNSIGNED_LONGS_EQUAL(0, read(0x1001, 0));
  // Clearing the history: write 0 to sub 0; anything else is refused.
  UNSIGNED_LONGS_EQUAL(0x06090030, write8(0x1003, 0, 1));  // CiA 301: invalid value, for 1..8 too
  UNSIGNED_LONGS_EQUAL(0x06090031, write8(0x1003, 0, 9));  // above the table range
  UNSIGNED_LONGS_EQUAL(0, write8(0x1003, 0, 0));
  UNSIGNED_LONGS_EQUAL(0, read(0x1003, 0));
}

TEST(ParamNode, FaultsGoToHistoryEmcyAndErrorRegister) {
  boot();
  nmt(0x01);
  (void)g_log.raise(Fault::SensorTimeout);
  g_cell.st.latched = Fault::SensorTimeout;
  g_node->tick(now);
  const CanFrame* e = g_port.last(0x090);
  CHECK(e != nullptr);
  LONGS_EQUAL(0x00, e->data[0]);
  LONGS_EQUAL(0x50, e->data[1]);  // 0x5000 device hardware
  UNSIGNED_LONGS_EQUAL(101, e->data[3] | (e->data[4] << 8));
  UNSIGNED_LONGS_EQUAL(0x81, read(0x1001, 0));
  // A counted fault repeating is recorded once.
  for (int k = 0; k < 5; ++k) (void)g_log.raise(Fault::RsiMalformed);
  g_node->tick(now);
  (void)g_log.raise(Fault::RsiMalformed);
  g_node->tick(now);
  UNSIGNED_LONGS_EQUAL(2, read(0x1003, 0));
  UNSIGNED_LONGS_EQUAL((201u << 16) | 0xFF00u, read(0x1003, 1));  // newest first
  UNSIGNED_LONGS_EQUAL((101u << 16) | 0x5000u, read(0x1003, 2));
  // The latch clears: EMCY error reset (code 0).
  g_cell.st.latched = Fault::None;
  const std::size_t before = g_port.count(0x090);
  g_node->tick(now);
  LONGS_EQUAL(before + 1, g_port.count(0x090));
  LONGS_EQUAL(0, g_port.last(0x090)->data[0] | g_port.last(0x090)->data[1]);
}

TEST(ParamNode, TelemetryTpdosWhileOperational) {
  boot();
  g_cell.st.force_n = fx::q16::lit(14.5);
  g_cell.st.correction_mm = fx::q16::lit(-0.75);
  g_cell.st.state = app::CellState::Force;
  g_cell.st.latched = Fault::None;
  g_cell.st.loop_us = 123;
  g_cell.st.loop_max_us = 456;
  for (int k = 0; k < 50; ++k, now += kMs) g_node->tick(now);
  LONGS_EQUAL(0, g_port.count(0x190));  // pre-operational: no PDOs
  nmt(0x01);
  for (int k = 0; k < 100; ++k, now += kMs) g_node->tick(now);  // 100 ms
  LONGS_EQUAL(10, g_port.count(0x190));
  LONGS_EQUAL(1, g_port.count(0x290));
  const CanFrame* t1 = g_port.last(0x190);
  LONGS_EQUAL(8, t1->dlc);
  UNSIGNED_LONGS_EQUAL(static_cast<std::uint32_t>(fx::q16::lit(14.5).raw()), le32(*t1, 0));
  UNSIGNED_LONGS_EQUAL(static_cast<std::uint32_t>(fx::q16::lit(-0.75).raw()), le32(*t1, 4));
  const CanFrame* t2 = g_port.last(0x290);
  LONGS_EQUAL(2, t2->data[0]);
  LONGS_EQUAL(0, t2->data[1]);
  LONGS_EQUAL(123, t2->data[4] | (t2->data[5] << 8));
  LONGS_EQUAL(456, t2->data[6] | (t2->data[7] << 8));
  UNSIGNED_LONGS_EQUAL(static_cast<std::uint32_t>(fx::q16::lit(14.5).raw()), read(0x3000, 0));  // also over SDO
  // No frame this node sends lies in the ATI sensor's 0x200-0x20F.
  for (std::size_t k = 0; k < g_port.n; ++k) CHECK_FALSE(g_port.sent[k].id >= 0x200 && g_port.sent[k].id <= 0x20F);
}

TEST(ParamNode, CommandsGoToTheCell) {
  boot();
  nmt(0x01);  // commands need no unlock
  UNSIGNED_LONGS_EQUAL(0, write8(0x2010, 0, 1));
  LONGS_EQUAL(static_cast<int>(app::CommandKind::Enable), static_cast<int>(g_cell.last.kind));
  CHECK_TRUE(g_cell.last.value == fx::q16::one());
  UNSIGNED_LONGS_EQUAL(0, write8(0x2011, 0, 1));
  LONGS_EQUAL(static_cast<int>(app::CommandKind::Approach), static_cast<int>(g_cell.last.kind));
  UNSIGNED_LONGS_EQUAL(0x06090032, write8(0x2012, 0, 0));  // commands take the value 1
  g_cell.accept = false;
  UNSIGNED_LONGS_EQUAL(0x08000022, write8(0x2014, 0, 1));  // tare refused by the state machine
  LONGS_EQUAL(static_cast<int>(app::CommandKind::Tare), static_cast<int>(g_cell.last.kind));
  g_cell.accept = true;
  UNSIGNED_LONGS_EQUAL(0, write8(0x2015, 0, 1));  // forget the learnt feedforward
  LONGS_EQUAL(static_cast<int>(app::CommandKind::ForgetPath), static_cast<int>(g_cell.last.kind));
  g_cell.st.passes_learnt = 3;  // what it forgets is reported
  UNSIGNED_LONGS_EQUAL(3, read(0x300B, 0));
}

TEST(ParamNode, ResetWaitsForTheRobotToStop) {
  boot();
  g_cell.st.correcting = true;
  const int before = g_cell.commands;
  nmt(0x81);
  LONGS_EQUAL(before + 1, g_cell.commands);
  LONGS_EQUAL(static_cast<int>(app::CommandKind::Retract), static_cast<int>(g_cell.last.kind));
  g_node->tick(now);
  LONGS_EQUAL(1, g_port.count(0x710));  // no reset yet
  g_cell.st.correcting = false;
  g_node->tick(now);
  LONGS_EQUAL(2, g_port.count(0x710));
}

TEST(ParamNode, NodeIdChangeAtResetCommunication) {
  boot();
  UNSIGNED_LONGS_EQUAL(0, write8(0x2F00, 0, 0x20));
  LONGS_EQUAL(kNode, g_node->node_id());  // not yet
  nmt(0x82);
  g_node->tick(now);
  LONGS_EQUAL(0x20, g_node->node_id());
  CHECK(g_port.last(0x720) != nullptr);
  CHECK_FALSE(g_node->handle_frame(frame(0x610, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), now));
  UNSIGNED_LONGS_EQUAL(0x400001A0, [&] {
    const CanFrame r = sdo({0x40, 0x00, 0x18, 0x01, 0, 0, 0, 0}, 0x20);
    return le32(r, 4);
  }());
}

// The RSI SENTYPE (0x2503, VISIBLE_STRING, 1..31 characters) is a variable-length object: every
// length the client announces, expedited or segmented, sized or not, writes exactly that text.
TEST(ParamNode, StringObjectSegmentedAndExpedited) {
  boot();
  // Segmented download, size 6 indicated: initiate 0x21; one segment t=0, n=1 unused, c=1 -> 0x03.
  CanFrame r = sdo({0x21, 0x03, 0x25, 0x00, 6, 0, 0, 0});
  LONGS_EQUAL(0x60, r.data[0]);
  r = sdo({0x03, 'B', 'e', 'l', 't', '_', '2', 0});
  LONGS_EQUAL(0x20, r.data[0]);
  CHECK(std::string_view("Belt_2") == g_node->params().cell.rsi.sen_type.view());
  // Segmented upload returns it: size 6, one segment 0x03 (n=1, c=1).
  r = sdo({0x40, 0x03, 0x25, 0x00, 0, 0, 0, 0});
  LONGS_EQUAL(0x41, r.data[0]);
  UNSIGNED_LONGS_EQUAL(6, le32(r, 4));
  r = sdo({0x60, 0, 0, 0, 0, 0, 0, 0});
  LONGS_EQUAL(0x03, r.data[0]);
  LONGS_EQUAL('2', r.data[6]);
  // Unsized segmented download (0x20) of 8 characters: 7 + 1 (t=1, n=6, c=1 -> 0x1D).
  LONGS_EQUAL(0x60, sdo({0x20, 0x03, 0x25, 0x00, 0, 0, 0, 0}).data[0]);
  LONGS_EQUAL(0x20, sdo({0x00, 'R', 'o', 'b', 'o', 't', '_', 'A'}).data[0]);
  LONGS_EQUAL(0x30, sdo({0x1D, '1', 0, 0, 0, 0, 0, 0}).data[0]);
  CHECK(std::string_view("Robot_A1") == g_node->params().cell.rsi.sen_type.view());
  // Expedited, 2 characters (n=2 -> 0x2B).
  LONGS_EQUAL(0x60, sdo({0x2B, 0x03, 0x25, 0x00, 'I', 'm', 0, 0}).data[0]);
  CHECK(std::string_view("Im") == g_node->params().cell.rsi.sen_type.view());
  // Refusals: a space (invalid value), 32 announced (too long); the text stays.
  UNSIGNED_LONGS_EQUAL(0x06090030, le32(sdo({0x27, 0x03, 0x25, 0x00, 'a', ' ', 'b', 0}), 4));
  UNSIGNED_LONGS_EQUAL(0x06070012, le32(sdo({0x21, 0x03, 0x25, 0x00, 32, 0, 0, 0}), 4));
  CHECK(std::string_view("Im") == g_node->params().cell.rsi.sen_type.view());
  // Saved and reloaded at reset node.
  UNSIGNED_LONGS_EQUAL(0, write32(0x1010, 1, kSaveSignature));
  nmt(0x81);
  g_node->tick(now);
  CHECK(std::string_view("Im") == g_node->params().cell.rsi.sen_type.view());
}

// CiA 302-3 as the running application answers it: 0x1F51 reads 1 (running); 0 (stop) or 2
// (reset) ask the board to restart into its bootloader, never mid-pass and never on a board
// without one; 3 (clear) is refused while running; 0x1F56 is the image CRC the board reports.
TEST(ParamNode, ProgramControlRestartsIntoTheBootloaderOnlyWhereThereIsOneAndNeverMidPass) {
  boot();
  UNSIGNED_LONGS_EQUAL(1, read(0x1F51, 1));
  UNSIGNED_LONGS_EQUAL(0, read(0x1F56, 1));
  UNSIGNED_LONGS_EQUAL(0x08000022, write8(0x1F51, 1, 0));  // no bootloader (beltforced, the plain images)
  CHECK_FALSE(g_node->bootloader_requested());
  g_node->set_program(0xF80BD7C7u, true);
  UNSIGNED_LONGS_EQUAL(0xF80BD7C7u, read(0x1F56, 1));
  UNSIGNED_LONGS_EQUAL(0, write8(0x1F51, 1, 1));            // start: running already
  UNSIGNED_LONGS_EQUAL(0x08000022, write8(0x1F51, 1, 3));   // clear: not the running program
  UNSIGNED_LONGS_EQUAL(0x06090031, write8(0x1F51, 1, 4));   // beyond the table's range
  g_cell.st.correcting = true;
  UNSIGNED_LONGS_EQUAL(0x08000022, write8(0x1F51, 1, 0));   // never while the cell corrects
  CHECK_FALSE(g_node->bootloader_requested());
  g_cell.st.correcting = false;
  UNSIGNED_LONGS_EQUAL(0, write8(0x1F51, 1, 0));
  CHECK_TRUE(g_node->bootloader_requested());
}

// Store and restore per group (CiA 301 0x1010/0x1011 sub 2 communication, sub 3 application):
// the group goes from the active set (or the defaults), the other group stays as stored; the
// effect is read back after NMT reset node, the way a PLC sees it.
TEST(ParamNode, StoreAndRestorePerGroupKeepTheOtherGroupAsStored) {
  boot();
  const auto f20 = static_cast<std::uint32_t>(fx::q16::lit(20.0).raw());
  const auto f_def = static_cast<std::uint32_t>(app::default_cell_config().f_ref_n.raw());
  UNSIGNED_LONGS_EQUAL(3, read(0x1010, 0));
  UNSIGNED_LONGS_EQUAL(0, write32(0x2200, 0, f20));     // application group
  const auto hb = [&](std::uint16_t ms) {  // 0x1017, u16: the communication group
    const CanFrame r = sdo({0x2B, 0x17, 0x10, 0, static_cast<std::uint8_t>(ms), static_cast<std::uint8_t>(ms >> 8), 0, 0});
    return r.data[0] == 0x60 ? 0u : le32(r, 4);
  };
  UNSIGNED_LONGS_EQUAL(0, hb(0));
  // Communication only: the heartbeat is stored, F_ref is not (nothing stored before: defaults).
  UNSIGNED_LONGS_EQUAL(0, write32(0x1010, 2, kSaveSignature));
  nmt(0x81);
  g_node->tick(now);
  UNSIGNED_LONGS_EQUAL(0, read(0x1017, 0));
  UNSIGNED_LONGS_EQUAL(f_def, read(0x2200, 0));
  // Application only: F_ref 20 stored, the stored heartbeat (0) kept although the active one is 1000.
  UNSIGNED_LONGS_EQUAL(0, write32(0x2200, 0, f20));
  UNSIGNED_LONGS_EQUAL(0, hb(1000));
  UNSIGNED_LONGS_EQUAL(0, write32(0x1010, 3, kSaveSignature));
  nmt(0x81);
  g_node->tick(now);
  UNSIGNED_LONGS_EQUAL(f20, read(0x2200, 0));
  UNSIGNED_LONGS_EQUAL(0, read(0x1017, 0));
  // Restore the application defaults: F_ref back to the default, the heartbeat stays as stored.
  UNSIGNED_LONGS_EQUAL(0x08000020, write32(0x1011, 3, kSaveSignature));
  UNSIGNED_LONGS_EQUAL(0, write32(0x1011, 3, kLoadSignature));
  nmt(0x81);
  g_node->tick(now);
  UNSIGNED_LONGS_EQUAL(f_def, read(0x2200, 0));
  UNSIGNED_LONGS_EQUAL(0, read(0x1017, 0));
}

// 0x1016:01 names another node: node 0 or this node's own ID with a time set is refused.
TEST(ParamNode, HeartbeatConsumerNamesAnotherNode) {
  boot();
  UNSIGNED_LONGS_EQUAL(0x06040043, write32(0x1016, 1, 0x00000064));  // node 0, 100 ms
  UNSIGNED_LONGS_EQUAL(0x06040043, write32(0x1016, 1, 0x00100064));  // ourselves (0x10)
  UNSIGNED_LONGS_EQUAL(0, write32(0x1016, 1, 0x00010064));           // the PLC at node 1
  UNSIGNED_LONGS_EQUAL(0x701, g_node->consumed_cob());
  UNSIGNED_LONGS_EQUAL(0, write32(0x1016, 1, 0));                    // off
  UNSIGNED_LONGS_EQUAL(0, g_node->consumed_cob());
}

// write_local (the robot program's F_ref): the rules of an SDO write of the row, without the CAN
// write lock (operational and not unlocked: an SDO write would answer 0x08000020).
TEST(ParamNode, LocalWriteKeepsEveryRuleOfTheRowButTheCanLock) {
  boot();
  nmt(0x01);  // operational, locked
  const std::uint32_t gen = g_node->generation();
  WriteResult w = g_node->write_local(0x2200, 0, fx::q16::from_int(20).raw());
  CHECK(w.abort == canopen::Abort::None);
  CHECK(g_node->params().cell.f_ref_n == fx::q16::from_int(20));
  CHECK(g_node->generation() != gen);  // the runtime applies it
  // Outside the working range (0..30 N): the cross-check's fault, the set unchanged, counted.
  const std::uint32_t refused = g_node->refused_writes();
  w = g_node->write_local(0x2200, 0, fx::q16::from_int(35).raw());
  CHECK(w.abort == canopen::Abort::ParamIncompatible);
  CHECK(w.fault == Fault::ReferenceOutOfRange);
  CHECK(g_node->params().cell.f_ref_n == fx::q16::from_int(20));
  UNSIGNED_LONGS_EQUAL(refused + 1, g_node->refused_writes());
  // Below the row's range.
  w = g_node->write_local(0x2200, 0, fx::q16::from_int(-1).raw());
  CHECK(w.abort == canopen::Abort::ValueTooLow);
  // While correcting a not-live row is refused; the live F_ref is taken.
  g_cell.st.correcting = true;
  w = g_node->write_local(0x2205, 0, fx::q16::from_int(4).raw());  // cell.approach_speed_mm_s
  CHECK(w.abort == canopen::Abort::DeviceState);
  CHECK(w.fault == Fault::ParameterLocked);
  w = g_node->write_local(0x2200, 0, fx::q16::from_int(18).raw());
  CHECK(w.abort == canopen::Abort::None);
  // Device rows (commands, telemetry) are not written this way.
  CHECK(g_node->write_local(0x2011, 0, 1).abort == canopen::Abort::NoObject);
  CHECK(g_node->write_local(0x3000, 0, 0).abort == canopen::Abort::NoObject);
}
