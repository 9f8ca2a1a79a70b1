// EMCY while the CAN controller refuses to send (bus-off): the EMCY of a fault raised then is sent
// once the port takes frames again, in the faults' order (found by the fault-injection soak,
// tests/soak: 503 can_bus_off was latched, retracted, and never reached the PLC as an EMCY, since
// the one EMCY was refused by the bus-off port and dropped).
#include <array>
#include <cstdint>
#include <optional>

#include "firmware/params/param_node.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::params;
using hal::CanFrame;

namespace {

struct BusOffPort {
  std::array<CanFrame, 64> sent{};
  std::size_t n = 0;
  bool bus_off = false;
  hal::IoResult send(const CanFrame& f) {
    if (bus_off) return hal::IoResult::Error;
    if (n < sent.size()) sent[n++] = f;
    return hal::IoResult::Ok;
  }
  hal::IoResult receive(CanFrame&) { return hal::IoResult::WouldBlock; }
  hal::IoResult set_filters(std::span<const hal::CanFilter>) { return hal::IoResult::Ok; }
  hal::CanStatus status() const { return {}; }
  std::size_t emcys(std::uint16_t fault) const {
    std::size_t c = 0;
    for (std::size_t k = 0; k < n; ++k)
      if (sent[k].id == 0x090 && (sent[k].data[3] | (sent[k].data[4] << 8)) == fault) ++c;
    return c;
  }
};
static_assert(hal::CanPort<BusOffPort>);

struct NoStore {
  std::int32_t load(std::span<std::uint8_t>) const { return 0; }
  hal::IoResult save(std::span<const std::uint8_t>) { return hal::IoResult::Ok; }
};
static_assert(hal::ParamStore<NoStore>);

struct StillCell {
  CellStatus st{};
  bool command(const app::Command&) { return true; }
  CellStatus status() { return st; }
};
static_assert(CellLink<StillCell>);

using Node = ParamNode<BusOffPort, NoStore, StillCell>;
BusOffPort g_port;
NoStore g_store;
StillCell g_cell;
FaultLog g_log;
std::optional<Node> g_node;  // static storage: the node holds two sets and a record

}  // namespace

TEST_GROUP(ParamNodeEmcy) {
  void setup() override {
    g_port = BusOffPort{};
    g_cell = StillCell{};
    g_log = FaultLog{};
    g_cell.st.faults = &g_log;
    g_node.emplace(g_port, g_store, g_cell);
    g_node->boot(0);
    g_node->tick(0);
  }
  void teardown() override { g_node.reset(); }
};

TEST(ParamNodeEmcy, FaultsRaisedWhileBusOffAreSentAfterTheRecovery) {
  g_port.bus_off = true;
  (void)g_log.raise(Fault::CanBusOff);
  g_cell.st.latched = Fault::CanBusOff;
  g_node->tick(1000);
  (void)g_log.raise(Fault::SensorTimeout);  // latching too (counted: CanBusOff rules), and the sensor is unreachable
  g_node->tick(2000);
  UNSIGNED_LONGS_EQUAL(2, g_node->emcy_waiting());
  g_port.bus_off = false;
  g_node->tick(3000);
  UNSIGNED_LONGS_EQUAL(1, g_port.emcys(503));
  UNSIGNED_LONGS_EQUAL(1, g_port.emcys(101));
  UNSIGNED_LONGS_EQUAL(0, g_node->emcy_waiting());
  // In the faults' order.
  std::size_t first503 = 0, first101 = 0;
  for (std::size_t k = g_port.n; k-- > 0;) {
    if (g_port.sent[k].id != 0x090) continue;
    const int f = g_port.sent[k].data[3] | (g_port.sent[k].data[4] << 8);
    if (f == 503) first503 = k;
    if (f == 101) first101 = k;
  }
  CHECK(first503 < first101);
  // Sent once: nothing more on the next tick.
  g_node->tick(4000);
  UNSIGNED_LONGS_EQUAL(1, g_port.emcys(503));
}

TEST(ParamNodeEmcy, ABoundedBacklogKeepsTheFirst) {
  g_port.bus_off = true;
  (void)g_log.raise(Fault::CanBusOff);
  g_cell.st.latched = Fault::CanBusOff;
  for (int k = 0; k < 20; ++k) {
    (void)g_log.raise(Fault::SensorTimeout);
    g_node->tick(static_cast<std::uint64_t>(k + 1) * 1000);
  }
  UNSIGNED_LONGS_EQUAL(kHistory, g_node->emcy_waiting());
  CHECK(g_node->emcy_lost() > 0);
  g_port.bus_off = false;
  g_node->tick(100000);
  UNSIGNED_LONGS_EQUAL(1, g_port.emcys(503));  // the latched fault's EMCY was kept
  UNSIGNED_LONGS_EQUAL(0, g_node->emcy_waiting());
}
