// The CAN tunnel's wire format: round trips of every frame shape, the size bound, each malformed
// kind (dropped whole), and the sequence rules. Portable: also runs on the Cortex-M7 target.
#include "firmware/net/can_tunnel.hpp"

#include <array>
#include <cstdint>

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::net::cantunnel;

namespace {

hal::CanFrame frame(std::uint32_t id, std::uint8_t dlc, bool ext = false, bool rtr = false) {
  hal::CanFrame f;
  f.id = id;
  f.dlc = dlc;
  f.extended = ext;
  f.rtr = rtr;
  for (std::uint8_t i = 0; i < dlc && !rtr; ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i + id);
  return f;
}

bool same(const hal::CanFrame& a, const hal::CanFrame& b) {
  if (a.id != b.id || a.dlc != b.dlc || a.extended != b.extended || a.rtr != b.rtr) return false;
  for (std::size_t i = 0; i < 8; ++i)
    if (a.data[i] != b.data[i]) return false;
  return true;
}

std::array<std::uint8_t, kMaxDatagram + 16> g_buf;
std::array<hal::CanFrame, kMaxFrames> g_out;

// A valid one-frame datagram (id 0x123, dlc 2) to corrupt.
std::size_t one_frame() {
  const hal::CanFrame f = frame(0x123, 2);
  return encode(Header{0, 7, 0}, std::span<const hal::CanFrame>(&f, 1), g_buf);
}

Malformed decode_n(std::size_t n) {
  Header h;
  return decode(std::span<const std::uint8_t>(g_buf.data(), n), h, g_out);
}

}  // namespace

TEST_GROUP(CanTunnel){};

TEST(CanTunnel, EveryFrameShapeRoundTrips) {
  std::array<hal::CanFrame, kMaxFrames> in{};
  in[0] = frame(0x000, 0);
  in[1] = frame(0x7FF, 8);
  in[2] = frame(0x1FFFFFFF, 8, true);
  in[3] = frame(0x581, 3);
  in[4] = frame(0x200, 4, false, true);  // RTR: dlc kept, no data
  in[5] = frame(0x12345, 1, true, true);
  for (std::size_t i = 6; i < kMaxFrames; ++i) in[i] = frame(static_cast<std::uint32_t>(0x100 + i), static_cast<std::uint8_t>(i % 9));
  const std::size_t n = encode(Header{kFlagSessionStart, 0xBEEF, 0}, in, g_buf);
  LONGS_EQUAL(kMaxDatagram, n);
  LONGS_EQUAL(213, n);
  Header h;
  LONGS_EQUAL(static_cast<long>(Malformed::None), static_cast<long>(decode(std::span<const std::uint8_t>(g_buf.data(), n), h, g_out)));
  LONGS_EQUAL(0xBEEF, h.seq);
  LONGS_EQUAL(kFlagSessionStart, h.flags);
  LONGS_EQUAL(kMaxFrames, h.count);
  for (std::size_t i = 0; i < kMaxFrames; ++i) CHECK(same(in[i], g_out[i]));
}

TEST(CanTunnel, WireLayoutIsTheDocumentedOne) {
  hal::CanFrame f = frame(0x123, 2);
  f.data[5] = 0x55;  // garbage past dlc is not sent
  const std::size_t n = encode(Header{0, 0x0102, 0}, std::span<const hal::CanFrame>(&f, 1), g_buf);
  LONGS_EQUAL(18, n);
  const std::uint8_t want[18] = {1, 0, 0x01, 0x02, 1, 0x00, 0x00, 0x01, 0x23, 2, 0xC3, 0xC4, 0, 0, 0, 0, 0, 0};
  MEMCMP_EQUAL(want, g_buf.data(), 18);
  const hal::CanFrame e = frame(0x18FF0001, 0, true, true);
  encode(Header{}, std::span<const hal::CanFrame>(&e, 1), g_buf);
  LONGS_EQUAL(0xD8, g_buf[5]);  // ext | rtr | id bits 28..24
}

TEST(CanTunnel, KeepAliveHasNoFrames) {
  const std::size_t n = encode(Header{0, 3, 0}, {}, g_buf);
  LONGS_EQUAL(kHeader, n);
  Header h;
  LONGS_EQUAL(static_cast<long>(Malformed::None), static_cast<long>(decode(std::span<const std::uint8_t>(g_buf.data(), n), h, g_out)));
  LONGS_EQUAL(0, h.count);
}

TEST(CanTunnel, EncodeRefusesWhatCannotBeSent) {
  std::array<hal::CanFrame, kMaxFrames + 1> many{};
  LONGS_EQUAL(0, encode(Header{}, many, g_buf));
  std::array<std::uint8_t, kHeader + kFrameBytes - 1> small{};
  const hal::CanFrame f = frame(1, 1);
  LONGS_EQUAL(0, encode(Header{}, std::span<const hal::CanFrame>(&f, 1), small));
  hal::CanFrame bad = frame(0x800, 1);  // standard id out of range
  LONGS_EQUAL(0, encode(Header{}, std::span<const hal::CanFrame>(&bad, 1), g_buf));
  bad = frame(0x20000000, 1, true);
  LONGS_EQUAL(0, encode(Header{}, std::span<const hal::CanFrame>(&bad, 1), g_buf));
  bad = frame(1, 1);
  bad.dlc = 9;
  LONGS_EQUAL(0, encode(Header{}, std::span<const hal::CanFrame>(&bad, 1), g_buf));
}

TEST(CanTunnel, EachMalformedKindIsRecognisedAndDeliversNothing) {
  const hal::CanFrame marker = frame(0x7AA, 1);
  g_out[0] = marker;
  std::size_t n = one_frame();
  LONGS_EQUAL(static_cast<long>(Malformed::TooShort), static_cast<long>(decode_n(4)));
  LONGS_EQUAL(static_cast<long>(Malformed::TooShort), static_cast<long>(decode_n(0)));
  g_buf[0] = 2;
  LONGS_EQUAL(static_cast<long>(Malformed::Version), static_cast<long>(decode_n(n)));
  n = one_frame();
  g_buf[1] = 0x80;
  LONGS_EQUAL(static_cast<long>(Malformed::Flags), static_cast<long>(decode_n(n)));
  n = one_frame();
  g_buf[1] = 0x08;  // the first reserved bit above the bus state field
  LONGS_EQUAL(static_cast<long>(Malformed::Flags), static_cast<long>(decode_n(n)));
  n = one_frame();
  g_buf[4] = kMaxFrames + 1;
  LONGS_EQUAL(static_cast<long>(Malformed::Count), static_cast<long>(decode_n(n)));
  n = one_frame();
  LONGS_EQUAL(static_cast<long>(Malformed::Length), static_cast<long>(decode_n(n - 1)));
  LONGS_EQUAL(static_cast<long>(Malformed::Length), static_cast<long>(decode_n(n + 1)));
  g_buf[4] = 2;  // says two frames, carries one
  LONGS_EQUAL(static_cast<long>(Malformed::Length), static_cast<long>(decode_n(n)));
  n = one_frame();
  g_buf[5] |= 0x20;  // reserved bit 29
  LONGS_EQUAL(static_cast<long>(Malformed::IdWord), static_cast<long>(decode_n(n)));
  n = one_frame();
  g_buf[7] = 0x08;  // standard id 0x823
  LONGS_EQUAL(static_cast<long>(Malformed::IdWord), static_cast<long>(decode_n(n)));
  n = one_frame();
  g_buf[9] = 9;
  LONGS_EQUAL(static_cast<long>(Malformed::Dlc), static_cast<long>(decode_n(n)));
  n = one_frame();
  g_buf[12] = 1;  // data[2] with dlc 2
  LONGS_EQUAL(static_cast<long>(Malformed::Padding), static_cast<long>(decode_n(n)));
  n = one_frame();
  g_buf[5] |= 0x40;  // RTR with data bytes
  LONGS_EQUAL(static_cast<long>(Malformed::Padding), static_cast<long>(decode_n(n)));
  CHECK(same(marker, g_out[0]));  // no malformed datagram wrote a frame
  // A second, bad frame spoils the whole datagram: the good first one is not delivered either.
  std::array<hal::CanFrame, 2> two{frame(0x100, 1), frame(0x101, 1)};
  n = encode(Header{}, two, g_buf);
  g_buf[kHeader + kFrameBytes + 4] = 12;
  LONGS_EQUAL(static_cast<long>(Malformed::Dlc), static_cast<long>(decode_n(n)));
  CHECK(same(marker, g_out[0]));
  // The output must hold the frames the datagram carries.
  n = encode(Header{}, two, g_buf);
  Header h;
  LONGS_EQUAL(static_cast<long>(Malformed::Count),
              static_cast<long>(decode(std::span<const std::uint8_t>(g_buf.data(), n), h, std::span<hal::CanFrame>(g_out.data(), 1))));
}

TEST(CanTunnel, SequenceCountsGapsDropsLateAndDuplicateAndFollowsRestarts) {
  SeqTracker t;
  auto at = [&](std::uint16_t seq, std::uint8_t flags = 0) { return t.check(Header{flags, seq, 0}); };
  CHECK(at(100) == SeqTracker::Verdict::Deliver);  // the first one sets the origin
  CHECK(at(101) == SeqTracker::Verdict::Deliver);
  CHECK(at(104) == SeqTracker::Verdict::Deliver);  // 102, 103 lost
  LONGS_EQUAL(2, t.lost);
  CHECK(at(104) == SeqTracker::Verdict::Stale);  // duplicate
  CHECK(at(102) == SeqTracker::Verdict::Stale);  // late
  LONGS_EQUAL(2, t.stale);
  CHECK(at(3) == SeqTracker::Verdict::Deliver);  // far behind: the peer restarted
  LONGS_EQUAL(1, t.restarts);
  CHECK(at(4) == SeqTracker::Verdict::Deliver);
  CHECK(at(0, kFlagSessionStart) == SeqTracker::Verdict::Deliver);  // restart within the window
  LONGS_EQUAL(2, t.restarts);
  LONGS_EQUAL(2, t.lost);
  // Wrap-around is in order.
  SeqTracker w;
  CHECK(w.check(Header{0, 0xFFFF, 0}) == SeqTracker::Verdict::Deliver);
  CHECK(w.check(Header{0, 0x0000, 0}) == SeqTracker::Verdict::Deliver);
  LONGS_EQUAL(0, w.lost);
  LONGS_EQUAL(0, w.restarts);
}

TEST(CanTunnel, BusStateFieldRoundTripsBesideSessionStart) {
  for (const BusState b : {BusState::NotReported, BusState::ErrorActive, BusState::ErrorPassive, BusState::BusOff}) {
    const std::uint8_t flags = with_bus_state(kFlagSessionStart, b);
    const std::size_t n = encode(Header{flags, 7, 0}, {}, g_buf);
    LONGS_EQUAL(kHeader, n);
    LONGS_EQUAL(flags, g_buf[1]);  // bits 1..2 on the wire, as documented
    Header h;
    LONGS_EQUAL(static_cast<long>(Malformed::None), static_cast<long>(decode(std::span<const std::uint8_t>(g_buf.data(), n), h, g_out)));
    LONGS_EQUAL(static_cast<long>(b), static_cast<long>(bus_state_of(h.flags)));
    LONGS_EQUAL(kFlagSessionStart, h.flags & kFlagSessionStart);
  }
  LONGS_EQUAL(0x06, with_bus_state(0, BusState::BusOff));
  LONGS_EQUAL(0x01, with_bus_state(with_bus_state(kFlagSessionStart, BusState::BusOff), BusState::NotReported));
}
