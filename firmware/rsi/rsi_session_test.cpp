// The session detector (rsi_session.hpp): each trigger, and no trigger on normal traffic with a
// late packet, a lost packet, a duplicate and a reordered one.
#include "firmware/rsi/rsi_session.hpp"

#include <cstddef>
#include <cstdint>

#include <CppUTest/TestHarness.h>

using namespace bf::rsi;

namespace {

constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint16_t kPort = 49152;

// (no printf: newlib-nano on the target has no %llu)
Ipoc make_ipoc(std::uint64_t v) {
  char rev[24];
  std::size_t n = 0;
  do {
    rev[n++] = static_cast<char>('0' + v % 10u);
    v /= 10u;
  } while (v != 0);
  Ipoc i;
  for (std::size_t k = 0; k < n; ++k) i.text[k] = rev[n - 1 - k];
  i.len = static_cast<std::uint8_t>(n);
  return i;
}

// One robot at 4 ms: IPOC advances by 4 (ms) per cycle, packets arrive on the caller's clock.
struct Robot {
  SessionConfig cfg{};
  SessionState s{};
  std::uint64_t t_ns = 10 * kMs;
  std::uint64_t ipoc = 4208862;
  std::uint16_t port = kPort;

  SessionTrigger packet_at(std::uint64_t t, std::uint64_t ip) {
    const Ipoc i = make_ipoc(ip);
    return on_robot_packet(cfg, s, SessionInput{port, true, t, &i});
  }
  // The next cycle on time.
  SessionTrigger next() {
    t_ns += 4 * kMs;
    ipoc += 4;
    return packet_at(t_ns, ipoc);
  }
  SessionTrigger greeting_at(std::uint64_t t) { return on_robot_packet(cfg, s, SessionInput{port, true, t, nullptr}); }
};

}  // namespace

TEST_GROUP(RsiSession){};

TEST(RsiSession, FirstPacketOpensTheFirstSessionAndSteadyTrafficNoMore) {
  Robot r;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::First);
  for (int k = 0; k < 10000; ++k) CHECK(r.next() == SessionTrigger::None);
  UNSIGNED_LONGS_EQUAL(1, r.s.n.sessions);
}

TEST(RsiSession, LateLostDuplicateAndReorderedPacketsAreTheSameSession) {
  Robot r;
  r.packet_at(r.t_ns, r.ipoc);
  for (int k = 0; k < 10; ++k) r.next();
  // late: the next packet arrives 9 ms after the last one (jitter), its IPOC is the next cycle's
  r.t_ns += 9 * kMs;
  r.ipoc += 4;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::None);
  // followed at once by the one after it
  r.t_ns += 1 * kMs;
  r.ipoc += 4;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::None);
  // lost: one cycle never arrives (IPOC advances by two cycles, 8 ms gap)
  r.t_ns += 8 * kMs;
  r.ipoc += 8;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::None);
  // a duplicate of that packet
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::None);
  // reordered: the next two cycles arrive swapped
  CHECK(r.packet_at(r.t_ns + 4 * kMs, r.ipoc + 8) == SessionTrigger::None);
  CHECK(r.packet_at(r.t_ns + 4 * kMs, r.ipoc + 4) == SessionTrigger::None);
  r.t_ns += 4 * kMs;
  r.ipoc += 8;
  for (int k = 0; k < 10; ++k) CHECK(r.next() == SessionTrigger::None);
  UNSIGNED_LONGS_EQUAL(1, r.s.n.sessions);
  UNSIGNED_LONGS_EQUAL(1, r.s.n.ipoc_reordered);
}

TEST(RsiSession, SilenceLongerThanTheGapOpensANewSession) {
  Robot r;  // gap 100 cycles x 4 ms = 400 ms
  r.packet_at(r.t_ns, r.ipoc);
  // exactly the gap: same session (IPOC advanced by the same 100 cycles: not more either)
  r.t_ns += 400 * kMs;
  r.ipoc += 400;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::None);
  // 1 ns more: a new one, whatever the IPOC says
  r.t_ns += 400 * kMs + 1;
  r.ipoc += 4;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::Silence);
  CHECK(silent_too_long(r.cfg, r.s, r.t_ns + 400 * kMs + 1));
  CHECK_FALSE(silent_too_long(r.cfg, r.s, r.t_ns + 400 * kMs));
  UNSIGNED_LONGS_EQUAL(2, r.s.n.sessions);
  UNSIGNED_LONGS_EQUAL(1, r.s.n.silence);
}

TEST(RsiSession, SilenceFollowsTheCycle) {
  Robot r;
  r.cfg.cycle_us = 12000;  // #IPO: 100 cycles = 1.2 s
  r.packet_at(r.t_ns, r.ipoc);
  CHECK(r.packet_at(r.t_ns + 1000 * kMs, r.ipoc + 1000) == SessionTrigger::None);
  CHECK(r.packet_at(r.t_ns + 2201 * kMs, r.ipoc + 1012) == SessionTrigger::Silence);
}

TEST(RsiSession, WithoutAClockSilenceIsNotJudged) {
  SessionConfig cfg;
  SessionState s;
  const Ipoc a = make_ipoc(100), b = make_ipoc(104);
  CHECK(on_robot_packet(cfg, s, SessionInput{kPort, false, 0, &a}) == SessionTrigger::First);
  CHECK(on_robot_packet(cfg, s, SessionInput{kPort, false, 0, &b}) == SessionTrigger::None);
}

TEST(RsiSession, ANewSourcePortOpensANewSession) {
  Robot r;
  r.packet_at(r.t_ns, r.ipoc);
  for (int k = 0; k < 5; ++k) r.next();
  // RSI_OFF; RSI_ON within 40 ms: a new socket, IPOC (the controller's clock) simply runs on
  r.port = 49153;
  r.t_ns += 40 * kMs;
  r.ipoc += 40;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::SourcePort);
  CHECK(r.next() == SessionTrigger::None);
  // an old-RSI greeting from yet another port: it opens the session (no IPOC needed)
  r.port = 49154;
  CHECK(r.greeting_at(r.t_ns + 20 * kMs) == SessionTrigger::SourcePort);
  UNSIGNED_LONGS_EQUAL(3, r.s.n.sessions);
  UNSIGNED_LONGS_EQUAL(2, r.s.n.source_port);
}

TEST(RsiSession, IpocBackwardsBeyondTheReorderWindowOpensANewSession) {
  Robot r;  // reorder window 2 cycles = 8 ms of IPOC
  r.packet_at(r.t_ns, r.ipoc);
  for (int k = 0; k < 5; ++k) r.next();
  CHECK(r.packet_at(r.t_ns + 4 * kMs, r.ipoc - 8) == SessionTrigger::None);  // within: reordered
  r.t_ns += 4 * kMs;
  CHECK(r.packet_at(r.t_ns, r.ipoc - 9) == SessionTrigger::IpocBack);
  // the new session's IPOC is the reference from now on
  r.ipoc -= 9;
  CHECK(r.next() == SessionTrigger::None);
  UNSIGNED_LONGS_EQUAL(1, r.s.n.ipoc_back);
}

TEST(RsiSession, IpocJumpBeyondTheLimitOpensANewSession) {
  Robot r;  // jump limit 100 cycles = 400 ms of IPOC
  r.packet_at(r.t_ns, r.ipoc);
  r.next();
  // 100 cycles lost (the robot would still run with Timeout > 100): same session
  r.t_ns += 4 * kMs;
  r.ipoc += 400;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::None);
  // one more millisecond of IPOC: new
  r.t_ns += 4 * kMs;
  r.ipoc += 401;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::IpocJump);
  UNSIGNED_LONGS_EQUAL(1, r.s.n.ipoc_jump);
  UNSIGNED_LONGS_EQUAL(2, r.s.n.sessions);
}

// An IPOC in finer units than ms (here us: 4000 per cycle) would make every packet a jump: the
// second jump in a row opens nothing and turns the IPOC rules off; the other rules stay.
TEST(RsiSession, IpocJumpsOnConsecutivePacketsTurnTheIpocRulesOff) {
  Robot r;
  r.packet_at(r.t_ns, r.ipoc);
  r.t_ns += 4 * kMs;
  r.ipoc += 4000;
  CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::IpocJump);  // one false session (at its start)
  for (int k = 0; k < 100; ++k) {
    r.t_ns += 4 * kMs;
    r.ipoc += 4000;
    CHECK(r.packet_at(r.t_ns, r.ipoc) == SessionTrigger::None);
  }
  CHECK(r.s.ipoc_untrusted);
  CHECK(r.packet_at(r.t_ns + 4 * kMs, 1) == SessionTrigger::None);  // IpocBack is off too
  r.port = 50000;
  CHECK(r.packet_at(r.t_ns + 8 * kMs, 2) == SessionTrigger::SourcePort);
  UNSIGNED_LONGS_EQUAL(3, r.s.n.sessions);
}

// Two restarts in a row, each a genuine jump, but with a normal packet between: both are taken.
TEST(RsiSession, JumpsSeparatedByNormalPacketsAreEachANewSession) {
  Robot r;
  r.packet_at(r.t_ns, r.ipoc);
  r.ipoc += 1000;
  CHECK(r.next() == SessionTrigger::IpocJump);
  CHECK(r.next() == SessionTrigger::None);
  r.ipoc += 1000;
  CHECK(r.next() == SessionTrigger::IpocJump);
  CHECK_FALSE(r.s.ipoc_untrusted);
}

TEST(RsiSession, IpocRulesCanBeTurnedOffAndSkipOpaqueTokens) {
  Robot r;
  r.cfg.use_ipoc = false;
  r.packet_at(r.t_ns, r.ipoc);
  CHECK(r.packet_at(r.t_ns + 4 * kMs, r.ipoc + 100000) == SessionTrigger::None);
  CHECK(r.packet_at(r.t_ns + 8 * kMs, 1) == SessionTrigger::None);

  Robot o;
  o.packet_at(o.t_ns, o.ipoc);
  Ipoc hex;
  hex.text[0] = '0';
  hex.text[1] = 'x';
  hex.text[2] = '1';
  hex.len = 3;
  CHECK(on_robot_packet(o.cfg, o.s, SessionInput{kPort, true, o.t_ns + 4 * kMs, &hex}) == SessionTrigger::None);
  UNSIGNED_LONGS_EQUAL(1, o.s.n.ipoc_opaque);
  // the decimal before it is still the reference
  CHECK(o.packet_at(o.t_ns + 8 * kMs, o.ipoc + 8) == SessionTrigger::None);
  CHECK(o.packet_at(o.t_ns + 12 * kMs, o.ipoc - 100) == SessionTrigger::IpocBack);
}

TEST(RsiSession, IpocValueParsesPlainDecimalsOnly) {
  std::uint64_t v = 7;
  CHECK(ipoc_value(make_ipoc(0), v));
  UNSIGNED_LONGS_EQUAL(0, v);
  CHECK(ipoc_value(make_ipoc(9999999999999999999ULL), v));  // 19 digits: the largest taken
  CHECK(v == 9999999999999999999ULL);
  Ipoc twenty = make_ipoc(10000000000000000000ULL);
  CHECK_FALSE(ipoc_value(twenty, v));
  CHECK_FALSE(ipoc_value(Ipoc{}, v));
  Ipoc minus;
  minus.text[0] = '-';
  minus.text[1] = '1';
  minus.len = 2;
  CHECK_FALSE(ipoc_value(minus, v));
  CHECK(v == 9999999999999999999ULL);  // unchanged on refusal
}

TEST(RsiSession, DelayIsKeptPerSessionAndSummed) {
  Robot r;
  r.packet_at(r.t_ns, r.ipoc);
  on_robot_delay(r.s, 3);
  r.next();
  on_robot_delay(r.s, 7);  // cumulative within a session: the last value counts
  UNSIGNED_LONGS_EQUAL(7, delay_total(r.s));
  r.port = 50000;
  CHECK(r.next() == SessionTrigger::SourcePort);
  UNSIGNED_LONGS_EQUAL(0, r.s.delay);
  on_robot_delay(r.s, 2);
  UNSIGNED_LONGS_EQUAL(9, delay_total(r.s));
}

TEST(RsiSession, ConfigValidation) {
  SessionConfig c;
  CHECK(valid(c));
  c.cycle_us = 0;
  CHECK_FALSE(valid(c));
  c = SessionConfig{};
  c.gap_cycles = 1'000'001;
  CHECK_FALSE(valid(c));
}
