#include "hal/linux/udp_link.hpp"

#include <array>
#include <cstring>
#include <thread>

#include <CppUTest/TestHarness.h>

using namespace bf::hal;

namespace {
constexpr std::uint32_t kLoopback = 0x7F000001;
std::span<const std::uint8_t> bytes(const char* s) { return {reinterpret_cast<const std::uint8_t*>(s), std::strlen(s)}; }
// Loopback delivery is synchronous in practice, but poll briefly instead of assuming it.
std::int32_t receive_wait(UdpLink& l, std::span<std::uint8_t> buf, Endpoint& from) {
  for (int i = 0; i < 1000; ++i) {
    const std::int32_t n = l.receive(buf, from);
    if (n != 0) return n;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return 0;
}
}  // namespace

TEST_GROUP(UdpLink) {
  UdpLink a, b;
  std::array<std::uint8_t, 64> buf{};
  Endpoint from{};
  void setup() override {
    CHECK_TEXT(a.open(Endpoint{kLoopback, 0}), a.error().c_str());
    CHECK_TEXT(b.open(Endpoint{kLoopback, 0}), b.error().c_str());
  }
};

TEST(UdpLink, ParsesAndFormatsIpv4) {
  std::uint32_t ip = 0;
  CHECK(parse_ipv4("192.168.1.2", ip));
  UNSIGNED_LONGS_EQUAL(0xC0A80102u, ip);
  CHECK_FALSE(parse_ipv4("192.168.1", ip));
  CHECK_FALSE(parse_ipv4("robot", ip));
  STRCMP_EQUAL("10.0.0.7", format_ipv4(0x0A000007).c_str());
}

TEST(UdpLink, NothingWaitingIsZero) { LONGS_EQUAL(0, a.receive(buf, from)); }

TEST(UdpLink, RoundTripReportsSender) {
  CHECK(a.local().port != 0);
  CHECK(a.send_to(bytes("<Rob/>"), b.local()) == IoResult::Ok);
  LONGS_EQUAL(6, receive_wait(b, buf, from));
  CHECK(from == a.local());
  MEMCMP_EQUAL("<Rob/>", buf.data(), 6);
}

TEST(UdpLink, AnEmptyDatagramIsToldApartFromNone) {
  CHECK(a.send_to(std::span<const std::uint8_t>(), b.local()) == IoResult::Ok);
  LONGS_EQUAL(kEmptyDatagram, receive_wait(b, buf, from));
  CHECK(from == a.local());
  LONGS_EQUAL(kNoDatagram, b.receive(buf, from));
}

TEST(UdpLink, TooLargeForBufferDroppedWhole) {
  (void)a.send_to(bytes("0123456789"), b.local());
  (void)a.send_to(bytes("ok"), b.local());
  std::array<std::uint8_t, 4> small{};
  LONGS_EQUAL(-1, receive_wait(b, small, from));
  LONGS_EQUAL(2, receive_wait(b, small, from));
  UNSIGNED_LONGS_EQUAL(1, b.truncated());
}

TEST(UdpLink, BindConflictIsAClearError) {
  UdpLink c;
  CHECK_FALSE(c.open(a.local()));
  CHECK(c.error().find("bind 127.0.0.1") != std::string::npos);
}

TEST(UdpLink, IcmpRefusalIsNotADatagram) {
  Endpoint gone = b.local();
  b.close();
  (void)a.send_to(bytes("x"), gone);
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  LONGS_EQUAL(0, a.receive(buf, from));
}
