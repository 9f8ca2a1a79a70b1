#include "firmware/rsi/rsi_link.hpp"

#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include "firmware/rsi/rsi_test_packets.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::rsi;
using fx::q16;

namespace {

// A one-slot datagram port: the test puts a datagram in, the link's reply is captured.
struct FakePort {
  std::array<std::uint8_t, 2048> in{};
  std::size_t in_len = 0;
  bool has_in = false;
  bool fail_rx = false;
  hal::Endpoint in_from{};
  std::array<std::uint8_t, 1024> out{};
  std::size_t out_len = 0;
  int sent = 0;
  hal::Endpoint sent_to{};
  hal::IoResult send_result = hal::IoResult::Ok;

  void put(std::string_view s, hal::Endpoint from) {
    for (std::size_t i = 0; i < s.size() && i < in.size(); ++i) in[i] = static_cast<std::uint8_t>(s[i]);
    in_len = s.size();
    has_in = true;
    in_from = from;
  }
  std::int32_t receive(std::span<std::uint8_t> buf, hal::Endpoint& from) {
    if (fail_rx) {
      fail_rx = false;
      return -1;
    }
    if (!has_in) return 0;
    has_in = false;
    if (in_len > buf.size()) return -1;
    from = in_from;
    if (in_len == 0) return hal::kEmptyDatagram;
    for (std::size_t i = 0; i < in_len; ++i) buf[i] = in[i];
    return static_cast<std::int32_t>(in_len);
  }
  hal::IoResult send_to(std::span<const std::uint8_t> buf, const hal::Endpoint& to) {
    if (send_result != hal::IoResult::Ok) return send_result;
    out_len = buf.size() < out.size() ? buf.size() : out.size();
    for (std::size_t i = 0; i < out_len; ++i) out[i] = buf[i];
    ++sent;
    sent_to = to;
    return hal::IoResult::Ok;
  }
  std::string_view reply() const { return {reinterpret_cast<const char*>(out.data()), out_len}; }
};
static_assert(hal::DatagramPort<FakePort>);

constexpr hal::Endpoint kRobot{0xC0A80114, 49152};  // 192.168.1.20:49152
constexpr hal::Endpoint kStranger{0xC0A80115, 49152};

LinkConfig robot_config() {
  LinkConfig c;
  c.robot = hal::Endpoint{kRobot.ipv4, 0};
  return c;
}

}  // namespace

TEST_GROUP(RsiLink){};

TEST(RsiLink, AnswersTheRobotEchoingIpoc) {
  FakePort port;
  FaultLog log;
  RsiLink link(port, robot_config(), &log);
  CHECK(link.poll().event == LinkEvent::Idle);
  port.put(test_packets::kMinimal, kRobot);
  const PollResult r = link.poll();
  CHECK(r.event == LinkEvent::Packet);
  CHECK(link.packet().rist.z == q16::ratio(64, 10));
  SenReply rep;
  rep.rkorr.z = q16::ratio(-1, 100);
  CHECK(link.reply(rep) == hal::IoResult::Ok);
  CHECK(port.sent_to == kRobot);
  CHECK(port.reply() ==
        "<Sen Type=\"ImFree\"><RKorr X=\"0.0000\" Y=\"0.0000\" Z=\"-0.0100\" A=\"0.0000\" B=\"0.0000\" C=\"0.0000\"/>"
        "<IPOC>123</IPOC></Sen>");
  // Once per packet.
  CHECK(link.reply(rep) == hal::IoResult::Error);
  CHECK_EQUAL(1, port.sent);
  CHECK_EQUAL(1U, link.counters().accepted);
  CHECK_EQUAL(1U, link.counters().replies);
  CHECK_EQUAL(1U, link.counters().reply_refused);
  CHECK(log.latched() == Fault::None);
}

TEST(RsiLink, WrongPeerIsCountedNotAnswered) {
  FakePort port;
  FaultLog log;
  RsiLink link(port, robot_config(), &log);
  port.put(test_packets::kMinimal, kStranger);
  CHECK(link.poll().event == LinkEvent::WrongPeer);
  CHECK_FALSE(link.reply_pending());
  CHECK(link.reply(SenReply{}) == hal::IoResult::Error);
  CHECK_EQUAL(0, port.sent);
  CHECK_EQUAL(1U, link.counters().wrong_peer);
  CHECK_EQUAL(1U, log.count(Fault::RsiWrongPeer));
  CHECK(log.latched() == Fault::None);  // Count reaction
}

TEST(RsiLink, ConfiguredPortIsEnforcedAndUnconfiguredAddressAcceptsNobody) {
  FakePort port;
  LinkConfig c = robot_config();
  c.robot.port = 49152;
  RsiLink link(port, c);
  port.put(test_packets::kMinimal, hal::Endpoint{kRobot.ipv4, 50000});
  CHECK(link.poll().event == LinkEvent::WrongPeer);
  port.put(test_packets::kMinimal, kRobot);
  CHECK(link.poll().event == LinkEvent::Packet);

  FakePort port2;
  RsiLink nobody(port2, LinkConfig{});
  port2.put(test_packets::kMinimal, kRobot);
  CHECK(nobody.poll().event == LinkEvent::WrongPeer);
}

TEST(RsiLink, BadPacketsRaiseTheirFaultAndAreNotAnswered) {
  FakePort port;
  FaultLog log;
  RsiLink link(port, robot_config(), &log);
  port.put("<Rob><RIst X=\"1e3\"/><IPOC>1</IPOC></Rob>", kRobot);
  PollResult r = link.poll();
  CHECK(r.event == LinkEvent::Rejected);
  CHECK(r.fault == Fault::RsiMalformed);
  CHECK(r.error == ParseError::Exponent);
  port.put("<Rob><Delay D=\"0\"/></Rob>", kRobot);
  CHECK(link.poll().fault == Fault::RsiMissingIpoc);
  port.put("<Rob><Delay D=\"99999999\"/><IPOC>1</IPOC></Rob>", kRobot);
  CHECK(link.poll().fault == Fault::RsiOutOfRange);
  std::array<char, 1100> big{};
  big.fill(' ');
  port.put(std::string_view(big.data(), big.size()), kRobot);
  CHECK(link.poll().fault == Fault::RsiOversize);
  port.fail_rx = true;
  CHECK(link.poll().event == LinkEvent::RxError);
  CHECK_EQUAL(0, port.sent);
  const LinkCounters& k = link.counters();
  CHECK_EQUAL(1U, k.malformed);
  CHECK_EQUAL(1U, k.missing_ipoc);
  CHECK_EQUAL(1U, k.out_of_range);
  CHECK_EQUAL(1U, k.oversize);
  CHECK_EQUAL(1U, k.rx_errors);
  CHECK_EQUAL(5U, k.datagrams);
  CHECK_EQUAL(1U, log.count(Fault::RsiOversize));
  CHECK(log.latched() == Fault::None);
}

// An IPOC that is not an unsigned decimal is a malformed packet: no reply (so no echo of it), no
// step, counted (issue 14: "12a34" and "-5" were answered with the next approach correction).
TEST(RsiLink, NonDecimalIpocIsMalformedAndNotAnswered) {
  FakePort port;
  FaultLog log;
  RsiLink link(port, robot_config(), &log);
  for (const char* pkt : {"<Rob><IPOC>12a34</IPOC></Rob>", "<Rob><IPOC>-5</IPOC></Rob>", "<Rob><IPOC>18446744073709551616</IPOC></Rob>"}) {
    port.put(pkt, kRobot);
    const PollResult r = link.poll();
    CHECK(r.event == LinkEvent::Rejected);
    CHECK(r.fault == Fault::RsiMalformed);
    CHECK(r.error == ParseError::BadIpoc);
  }
  CHECK_EQUAL(0, port.sent);
  CHECK_EQUAL(3U, link.counters().malformed);
  CHECK_EQUAL(0U, link.counters().accepted);
  CHECK_EQUAL(3U, log.count(Fault::RsiMalformed));
}

// A zero-length datagram from the robot is input, not silence: counted (empty and malformed),
// its fault raised, no reply.
TEST(RsiLink, AnEmptyDatagramIsCountedAsMalformedAndNotAnswered) {
  FakePort port;
  FaultLog log;
  RsiLink link(port, robot_config(), &log);
  port.put("", kRobot);
  const PollResult r = link.poll();
  CHECK(r.event == LinkEvent::Rejected);
  CHECK(r.fault == Fault::RsiMalformed);
  CHECK_EQUAL(0, port.sent);
  CHECK_EQUAL(1U, link.counters().empty);
  CHECK_EQUAL(1U, link.counters().malformed);
  CHECK_EQUAL(1U, link.counters().datagrams);
  CHECK_EQUAL(1U, log.count(Fault::RsiMalformed));
}

TEST(RsiLink, OldRsiGreetingOnlyBeforeTheFirstGoodPacket) {
  FakePort port;
  RsiLink link(port, robot_config());
  port.put(test_packets::kOldFirst, kRobot);
  CHECK(link.poll().event == LinkEvent::Greeting);
  port.put(test_packets::kOldStyle, kRobot);
  CHECK(link.poll().event == LinkEvent::Packet);
  CHECK(link.reply(SenReply{}) == hal::IoResult::Ok);
  port.put(test_packets::kOldFirst, kRobot);
  const PollResult r = link.poll();
  CHECK(r.event == LinkEvent::Rejected);
  CHECK(r.fault == Fault::RsiMissingIpoc);
  link.restart();
  port.put(test_packets::kOldFirst, kRobot);
  CHECK(link.poll().event == LinkEvent::Greeting);
  CHECK_EQUAL(2U, link.counters().greetings);
}

TEST(RsiLink, SendFailureIsCounted) {
  FakePort port;
  RsiLink link(port, robot_config());
  port.put(test_packets::kFull, kRobot);
  CHECK(link.poll().event == LinkEvent::Packet);
  port.send_result = hal::IoResult::WouldBlock;
  CHECK(link.reply(SenReply{}) == hal::IoResult::WouldBlock);
  CHECK_EQUAL(1U, link.counters().send_errors);
  CHECK_EQUAL(0U, link.counters().replies);
}

TEST(RsiLink, AkIsAddedWhenConfigured) {
  FakePort port;
  LinkConfig c = robot_config();
  c.send_ak = true;
  RsiLink link(port, c);
  port.put(test_packets::kMinimal, kRobot);
  CHECK(link.poll().event == LinkEvent::Packet);
  CHECK(link.reply(SenReply{}) == hal::IoResult::Ok);
  CHECK(port.reply().find("<AK A1=\"0.0000\"") != std::string_view::npos);
}

// A robot that restarts its RSI context at once (RSI_OFF; RSI_ON: a new socket, a new source
// port) opens a new session: its greeting is taken as one, not as fault 203.
TEST(RsiLink, NewSourcePortOpensASessionAndItsGreetingIsTaken) {
  FakePort port;
  FaultLog log;
  RsiLink link(port, robot_config(), &log);
  port.put(test_packets::kOldFirst, kRobot);
  PollResult r = link.poll(1'000'000);
  CHECK(r.event == LinkEvent::Greeting);
  CHECK(r.session == SessionTrigger::First);
  port.put(test_packets::kOldStyle, kRobot);
  r = link.poll(5'000'000);
  CHECK(r.event == LinkEvent::Packet);
  CHECK(r.session == SessionTrigger::None);
  CHECK(link.source() == kRobot);
  CHECK(link.reply(SenReply{}) == hal::IoResult::Ok);
  const hal::Endpoint again{kRobot.ipv4, 49153};
  port.put(test_packets::kOldFirst, again);
  r = link.poll(9'000'000);
  CHECK(r.event == LinkEvent::Greeting);
  CHECK(r.session == SessionTrigger::SourcePort);
  port.put(test_packets::kOldStyle, again);
  CHECK(link.poll(13'000'000).event == LinkEvent::Packet);
  CHECK(link.reply(SenReply{}) == hal::IoResult::Ok);
  CHECK(port.sent_to == again);
  CHECK_EQUAL(2U, link.session().n.sessions);
  CHECK_EQUAL(0U, log.count(Fault::RsiMissingIpoc));
  // the same port without silence: the greeting is a bad packet, as before
  port.put(test_packets::kOldFirst, again);
  CHECK(link.poll(17'000'000).fault == Fault::RsiMissingIpoc);
}

TEST(RsiLink, SilenceOnTheOwnersClockOpensASession) {
  FakePort port;
  RsiLink link(port, robot_config());
  port.put(test_packets::kMinimal, kRobot);
  CHECK(link.poll(0).session == SessionTrigger::First);
  port.put(test_packets::kMinimal, kRobot);  // (same IPOC: a duplicate, not a new session)
  CHECK(link.poll(400'000'000).session == SessionTrigger::None);
  port.put(test_packets::kMinimal, kRobot);
  CHECK(link.poll(800'000'001).session == SessionTrigger::Silence);
  // a malformed datagram is no packet: it opens nothing
  port.put("<Rob><IPOC>1", kRobot);
  CHECK(link.poll(2'000'000'000).session == SessionTrigger::None);
  CHECK_EQUAL(2U, link.session().n.sessions);
}
