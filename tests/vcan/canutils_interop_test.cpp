// Interop with can-utils on a real vcan: candump sees exactly the frames the firmware's port
// sends (IDs, flags, data; in order, nothing more), and frames injected with cansend/cangen
// reach the port through its kernel filter.
#include <string>
#include <vector>

#include "hal/linux/socketcan_port.hpp"
#include "tests/vcan/vcan_env.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::hal;
using bf::vcan_test::Child;
using bf::vcan_test::interface_or_fail;

namespace {
CanFrame make(std::uint32_t id, std::vector<std::uint8_t> d, bool ext = false, bool rtr = false) {
  CanFrame f;
  f.id = id;
  f.extended = ext;
  f.rtr = rtr;
  f.dlc = static_cast<std::uint8_t>(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) f.data[i] = d[i];
  return f;
}
// "(1700000000.000000) vcan0 123#DEADBEEF" -> "vcan0 123#DEADBEEF"
std::string strip_time(const std::string& l) {
  const auto p = l.find(") ");
  return p == std::string::npos ? l : l.substr(p + 2);
}
}  // namespace

TEST_GROUP(CanUtils) {
  std::string ifname;
  void setup() override { ifname = interface_or_fail(); }
};

TEST(CanUtils, CandumpSeesExactlyTheFramesWeSend) {
  SocketCanPort port;
  CHECK_TEXT(port.open(ifname), port.error().c_str());
  Child dump({"candump", "-L", ifname});
  CHECK(dump.started());
  // candump's socket must be bound before the frames that count: probe until it echoes one
  std::string line;
  bool synced = false;
  for (int i = 0; i < 100 && !synced; ++i) {
    (void)port.send(make(0x7EE, {0x5A}));
    while (dump.read_line(line, 20))
      if (strip_time(line) == ifname + " 7EE#5A") synced = true;
  }
  CHECK_TEXT(synced, "candump never showed the probe frame");
  while (dump.read_line(line, 50)) {
  }  // drop duplicate probes

  const std::vector<CanFrame> frames = {
      make(0x200, {}),                                        // ATI read-SG request (DLC 0)
      make(0x206, {0x03}),                                    // set active calibration 3
      make(0x123, {0xDE, 0xAD, 0xBE, 0xEF}),
      make(0x12345678, {0x01, 0x02}, true),
      make(0x7FF, {}, false, true),
      make(0x0, {0, 1, 2, 3, 4, 5, 6, 7}),
  };
  const std::vector<std::string> want = {"200#", "206#03", "123#DEADBEEF", "12345678#0102", "7FF#R", "000#0001020304050607"};
  for (const auto& f : frames) CHECK(port.send(f) == IoResult::Ok);
  std::vector<std::string> got;
  while (got.size() < want.size() + 1 && dump.read_line(line, got.size() < want.size() ? 2000 : 200))
    got.push_back(strip_time(line));
  UNSIGNED_LONGS_EQUAL(want.size(), got.size());  // nothing extra within 200 ms either
  for (std::size_t i = 0; i < want.size() && i < got.size(); ++i) STRCMP_EQUAL((ifname + " " + want[i]).c_str(), got[i].c_str());
}

TEST(CanUtils, CansendFramesReachThePortThroughItsFilter) {
  SocketCanPort port;
  CHECK(port.open(ifname));
  const CanFilter board[] = {{0x200, 0x7F0}};
  CHECK(port.set_filters(board) == bf::hal::IoResult::Ok);
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 123#11"));  // filtered out
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 200#0102030405060708"));
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 201#AABBCCDDEEFF"));
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 20F#R"));
  CanFrame f;
  CHECK(port.receive(f) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(0x200, f.id);
  UNSIGNED_LONGS_EQUAL(8, f.dlc);
  UNSIGNED_LONGS_EQUAL(0x08, f.data[7]);
  CHECK(port.receive(f) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(0x201, f.id);
  UNSIGNED_LONGS_EQUAL(6, f.dlc);
  UNSIGNED_LONGS_EQUAL(0xFF, f.data[5]);
  CHECK(port.receive(f) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(0x20F, f.id);
  CHECK(f.rtr);
  CHECK(port.receive(f) == IoResult::WouldBlock);
}

TEST(CanUtils, CangenBurstAllCounted) {
  SocketCanPort port;
  CHECK(port.open(ifname));
  const CanFilter only[] = {{0x333, 0x7FF}};
  CHECK(port.set_filters(only) == bf::hal::IoResult::Ok);
  // 500 back-to-back frames overrun the default socket queue (~280 frames): every one is either
  // received or counted as dropped; the drop count arrives with the trailing frame
  LONGS_EQUAL(0, bf::vcan_test::run("cangen " + ifname + " -n 500 -g 0 -I 333 -L 8 -D i"));
  int n = 0;
  CanFrame f;
  while (port.receive(f) == IoResult::Ok) {
    CHECK(f.id == 0x333 && f.dlc == 8);
    ++n;
  }
  LONGS_EQUAL(0, bf::vcan_test::run("cansend " + ifname + " 333#FF"));
  while (port.receive(f) == IoResult::Ok) ++n;
  LONGS_EQUAL(501, n + static_cast<int>(port.status().rx_overflows));
}
