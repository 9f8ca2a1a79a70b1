#include "hal/virtual/virtual_datagram.hpp"

#include <array>
#include <cstring>

#include <CppUTest/TestHarness.h>

using namespace bf::hal;

namespace {
constexpr Endpoint kRobot{0xC0A80101, 49152};   // 192.168.1.1
constexpr Endpoint kSensor{0xC0A80102, 59152};  // 192.168.1.2
constexpr Endpoint kOther{0xC0A80109, 49152};
VirtualDatagramNet g_net;  // ~70 KB: static, not on the stack
std::span<const std::uint8_t> bytes(const char* s) {
  return {reinterpret_cast<const std::uint8_t*>(s), std::strlen(s)};
}
}  // namespace

TEST_GROUP(VirtualDatagram) {
  VirtualDatagramNet& net = g_net;
  VirtualClock clock;
  VirtualDatagramPort* robot = nullptr;
  VirtualDatagramPort* sensor = nullptr;
  std::array<std::uint8_t, 64> buf{};
  Endpoint from{};
  void setup() override {
    net = VirtualDatagramNet{};
    robot = net.bind(kRobot);
    sensor = net.bind(kSensor);
  }
};

TEST(VirtualDatagram, RoutesByEndpointAndReportsSender) {
  CHECK(robot->send_to(bytes("<Rob/>"), kSensor) == IoResult::Ok);
  LONGS_EQUAL(0, robot->receive(buf, from));
  LONGS_EQUAL(6, sensor->receive(buf, from));
  CHECK(from == kRobot);
  MEMCMP_EQUAL("<Rob/>", buf.data(), 6);
  LONGS_EQUAL(0, sensor->receive(buf, from));
}

TEST(VirtualDatagram, BindRejectsDuplicateEndpoint) {
  POINTERS_EQUAL(nullptr, net.bind(kRobot));
  CHECK(net.bind(kOther) != nullptr);
}

TEST(VirtualDatagram, ForeignPeerIsReportedNotFiltered) {
  (void)net.inject(kOther, bytes("x"), kSensor);
  LONGS_EQUAL(1, sensor->receive(buf, from));
  CHECK(from == kOther);
}

TEST(VirtualDatagram, OversizeForBufferIsDroppedWhole) {
  (void)robot->send_to(bytes("0123456789"), kSensor);
  (void)robot->send_to(bytes("ok"), kSensor);
  std::array<std::uint8_t, 4> small{};
  LONGS_EQUAL(-1, sensor->receive(small, from));
  LONGS_EQUAL(2, sensor->receive(small, from));
}

TEST(VirtualDatagram, AnEmptyDatagramIsToldApartFromNone) {
  (void)robot->send_to(std::span<const std::uint8_t>(), kSensor);
  LONGS_EQUAL(kEmptyDatagram, sensor->receive(buf, from));
  CHECK(from == kRobot);
  LONGS_EQUAL(kNoDatagram, sensor->receive(buf, from));
}

TEST(VirtualDatagram, TooLargeForLinkIsError) {
  static std::array<std::uint8_t, VirtualDatagramPort::kMaxPayload + 1> big{};
  CHECK(robot->send_to(big, kSensor) == IoResult::Error);
}

TEST(VirtualDatagram, UnroutableAndQueueOverflowCounted) {
  (void)robot->send_to(bytes("a"), Endpoint{0x01020304, 1});
  UNSIGNED_LONGS_EQUAL(1, net.unroutable());
  for (std::size_t i = 0; i < VirtualDatagramPort::kQueue + 2; ++i) (void)robot->send_to(bytes("a"), kSensor);
  UNSIGNED_LONGS_EQUAL(2, sensor->overflows());
}

TEST(VirtualDatagram, DropAndDelay) {
  net.drop_every(2);
  for (int i = 0; i < 4; ++i) (void)robot->send_to(bytes("a"), kSensor);
  UNSIGNED_LONGS_EQUAL(2, net.dropped());
  UNSIGNED_LONGS_EQUAL(2, sensor->pending());
  net.drop_every(0);
  while (sensor->receive(buf, from) > 0) {
  }
  net.set_clock(&clock);
  net.set_delay_ns(4'000'000);  // one RSI cycle late
  (void)robot->send_to(bytes("late"), kSensor);
  LONGS_EQUAL(0, sensor->receive(buf, from));
  clock.advance_us(3999);
  LONGS_EQUAL(0, sensor->receive(buf, from));
  clock.advance_us(1);
  LONGS_EQUAL(4, sensor->receive(buf, from));
}
