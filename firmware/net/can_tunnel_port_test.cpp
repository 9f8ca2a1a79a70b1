// CanTunnelPort (a hal::CanPort over any datagram link) against a scripted link: frames both
// ways, the learned peer, filters, the bounded ring, malformed and foreign datagrams counted and
// dropped, loss visible in the counters and never as a bus state. Portable: runs on target too.
#include "firmware/net/can_tunnel_port.hpp"

#include <array>
#include <cstdint>

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::net;

namespace {

// A datagram link with a fixed inbox and a record of the last datagram sent.
struct FakeLink {
  struct Dg {
    std::array<std::uint8_t, 256> b{};
    std::size_t n = 0;
    hal::Endpoint from{};
  };
  std::array<Dg, 8> inbox{};
  std::size_t head = 0, count = 0;
  Dg last_out{};
  hal::Endpoint last_to{};
  int sent = 0;
  hal::IoResult send_result = hal::IoResult::Ok;

  void push(std::span<const std::uint8_t> d, const hal::Endpoint& from) {
    Dg& g = inbox[(head + count++) % inbox.size()];
    for (std::size_t i = 0; i < d.size(); ++i) g.b[i] = d[i];
    g.n = d.size();
    g.from = from;
  }
  std::int32_t receive(std::span<std::uint8_t> buf, hal::Endpoint& from) {
    if (count == 0) return 0;
    Dg& g = inbox[head];
    head = (head + 1) % inbox.size();
    --count;
    if (g.n > buf.size()) return -1;
    for (std::size_t i = 0; i < g.n; ++i) buf[i] = g.b[i];
    from = g.from;
    return static_cast<std::int32_t>(g.n);
  }
  hal::IoResult send_to(std::span<const std::uint8_t> d, const hal::Endpoint& to) {
    if (send_result != hal::IoResult::Ok) return send_result;
    for (std::size_t i = 0; i < d.size(); ++i) last_out.b[i] = d[i];
    last_out.n = d.size();
    last_to = to;
    ++sent;
    return hal::IoResult::Ok;
  }
};
static_assert(hal::DatagramPort<FakeLink>);
static_assert(hal::CanPort<CanTunnelPort<FakeLink>>);

constexpr hal::Endpoint kHost{0x0A000202, 40001}, kOther{0x0A000202, 40002};

hal::CanFrame frame(std::uint32_t id, std::uint8_t b0) {
  hal::CanFrame f;
  f.id = id;
  f.dlc = 1;
  f.data[0] = b0;
  return f;
}

std::array<std::uint8_t, cantunnel::kMaxDatagram + 8> g_dg;

void push_frames(FakeLink& l, std::uint16_t seq, std::span<const hal::CanFrame> fs, const hal::Endpoint& from = kHost) {
  const std::size_t n = cantunnel::encode(cantunnel::Header{0, seq, 0}, fs, g_dg);
  CHECK(n > 0);
  l.push(std::span<const std::uint8_t>(g_dg.data(), n), from);
}
void push_one(FakeLink& l, std::uint16_t seq, const hal::CanFrame& f, const hal::Endpoint& from = kHost) {
  push_frames(l, seq, std::span<const hal::CanFrame>(&f, 1), from);
}

}  // namespace

TEST_GROUP(CanTunnelPort){};

TEST(CanTunnelPort, LearnsItsPeerAndCarriesFramesBothWays) {
  FakeLink link;
  CanTunnelPort<FakeLink> port(link, CanTunnelConfig{});
  // Nobody on the tunnel yet: the frame is lost as on an empty bus, counted, no error.
  CHECK(hal::IoResult::Ok == port.send(frame(0x700, 5)));
  LONGS_EQUAL(1, port.counters().tx_no_peer);
  LONGS_EQUAL(0, link.sent);
  hal::CanFrame f;
  CHECK(hal::IoResult::WouldBlock == port.receive(f));

  const std::array<hal::CanFrame, 2> two{frame(0x201, 1), frame(0x202, 2)};
  push_frames(link, 0, two);
  CHECK(hal::IoResult::Ok == port.receive(f));
  LONGS_EQUAL(0x201, f.id);
  CHECK(hal::IoResult::Ok == port.receive(f));
  LONGS_EQUAL(0x202, f.id);
  LONGS_EQUAL(2, f.data[0]);
  CHECK(hal::IoResult::WouldBlock == port.receive(f));
  CHECK(port.has_peer());

  CHECK(hal::IoResult::Ok == port.send(frame(0x181, 9)));
  CHECK(link.last_to == kHost);
  cantunnel::Header h;
  std::array<hal::CanFrame, cantunnel::kMaxFrames> got{};
  CHECK(cantunnel::Malformed::None == cantunnel::decode(std::span<const std::uint8_t>(link.last_out.b.data(), link.last_out.n), h, got));
  LONGS_EQUAL(1, h.count);
  LONGS_EQUAL(0x181, got[0].id);
  LONGS_EQUAL(9, got[0].data[0]);
  LONGS_EQUAL(cantunnel::kFlagSessionStart, h.flags);  // our first datagram
  LONGS_EQUAL(0, h.seq);
  CHECK(hal::IoResult::Ok == port.keepalive());
  CHECK(cantunnel::Malformed::None == cantunnel::decode(std::span<const std::uint8_t>(link.last_out.b.data(), link.last_out.n), h, got));
  LONGS_EQUAL(0, h.count);
  LONGS_EQUAL(1, h.seq);
  LONGS_EQUAL(0, h.flags);
  LONGS_EQUAL(2, port.counters().tx_datagrams);
}

TEST(CanTunnelPort, GarbageIsCountedByKindAndNeverDelivered) {
  FakeLink link;
  CanTunnelPort<FakeLink> port(link, CanTunnelConfig{});
  const std::uint8_t junk[] = {'h', 'e', 'l', 'l', 'o', '!'};
  link.push(junk, kHost);
  const std::uint8_t bad_dlc[] = {1, 0, 0, 0, 1, 0, 0, 1, 0, 9, 0, 0, 0, 0, 0, 0, 0, 0};
  link.push(bad_dlc, kHost);
  link.push(std::span<const std::uint8_t>(junk, 2), kHost);
  hal::CanFrame f;
  CHECK(hal::IoResult::WouldBlock == port.receive(f));
  LONGS_EQUAL(3, port.counters().malformed);
  LONGS_EQUAL(1, port.counters().malformed_by[static_cast<std::size_t>(cantunnel::Malformed::Version)]);
  LONGS_EQUAL(1, port.counters().malformed_by[static_cast<std::size_t>(cantunnel::Malformed::Dlc)]);
  LONGS_EQUAL(1, port.counters().malformed_by[static_cast<std::size_t>(cantunnel::Malformed::TooShort)]);
  CHECK(!port.has_peer());  // garbage teaches no peer
  const hal::CanStatus s = port.status();
  CHECK(s.state == hal::CanBusState::ErrorActive);
  LONGS_EQUAL(3, s.error_frames);
  // An oversize datagram (the link cannot hand it over whole) is counted too.
  std::array<std::uint8_t, 240> big{};
  big[0] = 1;
  link.push(big, kHost);
  CHECK(hal::IoResult::WouldBlock == port.receive(f));
  LONGS_EQUAL(1, port.counters().rx_too_big);
}

TEST(CanTunnelPort, LossIsCountedNotABusStateAndLateDuplicatesAreDropped) {
  FakeLink link;
  CanTunnelPort<FakeLink> port(link, CanTunnelConfig{});
  hal::CanFrame f;
  push_one(link, 10, frame(0x1, 1));
  push_one(link, 13, frame(0x2, 2));  // 11, 12 lost
  push_one(link, 13, frame(0x2, 2));  // duplicate
  push_one(link, 14, frame(0x3, 3));
  int n = 0;
  while (port.receive(f) == hal::IoResult::Ok) ++n;
  LONGS_EQUAL(3, n);
  LONGS_EQUAL(2, port.sequence().lost);
  LONGS_EQUAL(1, port.sequence().stale);
  CHECK(port.status().state == hal::CanBusState::ErrorActive);
  LONGS_EQUAL(0, port.status().rx_overflows);
}

TEST(CanTunnelPort, FixedPeerIgnoresOthersLearningPeerFollowsTheLatest) {
  FakeLink link;
  CanTunnelPort<FakeLink> fixed(link, CanTunnelConfig{kHost, false});
  hal::CanFrame f;
  push_one(link, 0, frame(0x10, 1), kOther);
  CHECK(hal::IoResult::WouldBlock == fixed.receive(f));
  LONGS_EQUAL(1, fixed.counters().wrong_peer);
  CHECK(hal::IoResult::Ok == fixed.send(frame(0x11, 1)));
  CHECK(link.last_to == kHost);

  FakeLink l2;
  CanTunnelPort<FakeLink> learning(l2, CanTunnelConfig{});
  push_one(l2, 50, frame(0x10, 1), kHost);
  push_one(l2, 0, frame(0x10, 2), kOther);  // a new sender: its own sequence, not "late"
  int n = 0;
  while (learning.receive(f) == hal::IoResult::Ok) ++n;
  LONGS_EQUAL(2, n);
  CHECK(learning.peer() == kOther);
  LONGS_EQUAL(0, learning.sequence().stale);
}

TEST(CanTunnelPort, FiltersApplyOnArrivalAndTheRingIsBounded) {
  FakeLink link;
  CanTunnelPort<FakeLink> port(link, CanTunnelConfig{});
  const hal::CanFilter only_0x58x{0x580, 0x7F0};
  CHECK(hal::IoResult::Ok == port.set_filters(std::span<const hal::CanFilter>(&only_0x58x, 1)));
  const std::array<hal::CanFrame, 2> mixed{frame(0x581, 1), frame(0x601, 2)};
  push_frames(link, 0, mixed);
  hal::CanFrame f;
  CHECK(hal::IoResult::Ok == port.receive(f));
  LONGS_EQUAL(0x581, f.id);
  CHECK(hal::IoResult::WouldBlock == port.receive(f));
  LONGS_EQUAL(1, port.counters().filtered);
  std::array<hal::CanFilter, CanTunnelPort<FakeLink>::kMaxFilters + 1> many{};
  CHECK(hal::IoResult::Error == port.set_filters(many));
  CHECK(hal::IoResult::Ok == port.set_filters({}));

  // Full datagrams beyond the ring: drain() stops while the ring lacks room for a full datagram,
  // so a datagram waits in the link rather than being cut; nothing is lost.
  std::array<hal::CanFrame, cantunnel::kMaxFrames> sixteen{};
  for (std::size_t i = 0; i < sixteen.size(); ++i) sixteen[i] = frame(static_cast<std::uint32_t>(i), 0);
  for (std::uint16_t s = 1; s <= 3; ++s) push_frames(link, s, sixteen);
  int n = 0;
  while (port.receive(f) == hal::IoResult::Ok) ++n;
  LONGS_EQUAL(48, n);
  LONGS_EQUAL(0, port.status().rx_overflows);
}

TEST(CanTunnelPort, LinkRefusalAndUnencodableFramesAreErrors) {
  FakeLink link;
  CanTunnelPort<FakeLink> port(link, CanTunnelConfig{kHost, false});
  hal::CanFrame bad = frame(0x900, 1);  // standard id > 0x7FF
  CHECK(hal::IoResult::Error == port.send(bad));
  link.send_result = hal::IoResult::Error;
  CHECK(hal::IoResult::Error == port.send(frame(0x100, 1)));
  LONGS_EQUAL(2, port.counters().tx_errors);
  link.send_result = hal::IoResult::Ok;
  CHECK(hal::IoResult::Ok == port.send(frame(0x100, 1)));
  LONGS_EQUAL(cantunnel::kFlagSessionStart, link.last_out.b[1]);  // refused sends did not use sequence 0
}

TEST(CanTunnelPort, BusStateIsTheOneTheBridgeReports) {
  FakeLink link;
  CanTunnelPort<FakeLink> port(link, CanTunnelConfig{});
  auto push_state = [&](std::uint16_t seq, cantunnel::BusState b) {
    const std::size_t n = cantunnel::encode(cantunnel::Header{cantunnel::with_bus_state(0, b), seq, 0}, {}, g_dg);
    link.push(std::span<const std::uint8_t>(g_dg.data(), n), kHost);
    port.drain();
  };
  CHECK(hal::CanBusState::ErrorActive == port.status().state);  // nothing reported yet
  push_state(0, cantunnel::BusState::NotReported);
  CHECK(hal::CanBusState::ErrorActive == port.status().state);
  push_state(1, cantunnel::BusState::BusOff);
  CHECK(hal::CanBusState::BusOff == port.status().state);
  LONGS_EQUAL(1, port.status().bus_off_count);
  push_state(2, cantunnel::BusState::NotReported);  // a datagram without a report keeps the state
  CHECK(hal::CanBusState::BusOff == port.status().state);
  push_state(3, cantunnel::BusState::BusOff);  // still off: one event
  LONGS_EQUAL(1, port.status().bus_off_count);
  push_state(4, cantunnel::BusState::ErrorActive);
  CHECK(hal::CanBusState::ErrorActive == port.status().state);

  // A client's request rides on this and every later datagram.
  CHECK(hal::IoResult::Ok == port.request_bus_state(cantunnel::BusState::BusOff));
  cantunnel::Header h;
  std::array<hal::CanFrame, cantunnel::kMaxFrames> got{};
  CHECK(cantunnel::Malformed::None == cantunnel::decode(std::span<const std::uint8_t>(link.last_out.b.data(), link.last_out.n), h, got));
  CHECK(cantunnel::BusState::BusOff == cantunnel::bus_state_of(h.flags));
  CHECK(hal::IoResult::Ok == port.send(frame(0x181, 1)));
  CHECK(cantunnel::Malformed::None == cantunnel::decode(std::span<const std::uint8_t>(link.last_out.b.data(), link.last_out.n), h, got));
  CHECK(cantunnel::BusState::BusOff == cantunnel::bus_state_of(h.flags));
}
