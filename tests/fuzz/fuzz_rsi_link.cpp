// libFuzzer: the whole RSI link (firmware/rsi/rsi_link.hpp), datagram in -> reply out, over a
// sequence of datagrams. fuzz_rsi_parser drives the parser alone; this target drives RsiLink:
// peer check, parser, session detector, counters and the formatted reply.
//
// Input: up to 8 datagrams (further ones are ignored: the cap keeps the target fast) separated by a 0x00 byte followed by one control byte c (the first datagram
// has c = 0): c & 3 = the sender (0 the robot, 1 the robot from another source port, 2 a stranger,
// 3 the robot from port + 1), (c >> 2) & 3 = the clock advance before it (0: one 4 ms cycle,
// 1: none, 2: 1 s of silence, 3: 1 ms).
// Invariants (a break is a crash):
//   * a reply goes out only for a well-formed packet from the robot (parse_rob() Ok, called here
//     independently on the same bytes), and every such packet is answered;
//   * the reply carries exactly that packet's IPOC: an unsigned decimal of 1..24 characters whose
//     value fits 64 bits, as it appears in the datagram;
//   * a datagram that is not answered is counted under exactly one counter (malformed, oversize,
//     missing IPOC, out of range, greeting, wrong peer, receive error); reply() then refuses.
//     (An empty datagram is hal::kEmptyDatagram, hal/datagram.hpp: malformed, and counted as empty too.)
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "firmware/rsi/rsi_link.hpp"

namespace {

using namespace bf;
using namespace bf::rsi;

constexpr hal::Endpoint kRobot{0xC0A80114, 49152};
constexpr hal::Endpoint kStranger{0xC0A80115, 49152};

struct Port {
  std::span<const std::uint8_t> in{};
  bool has_in = false;
  hal::Endpoint from{};
  std::array<char, 2048> out{};
  std::size_t out_len = 0;
  int sent = 0;
  std::int32_t receive(std::span<std::uint8_t> buf, hal::Endpoint& f) {
    if (!has_in) return hal::kNoDatagram;
    has_in = false;
    if (in.size() > buf.size()) return hal::kDatagramError;  // does not fit: dropped whole (hal/datagram.hpp)
    f = from;
    if (in.empty()) return hal::kEmptyDatagram;
    for (std::size_t i = 0; i < in.size(); ++i) buf[i] = in[i];
    return static_cast<std::int32_t>(in.size());
  }
  hal::IoResult send_to(std::span<const std::uint8_t> buf, const hal::Endpoint&) {
    if (buf.size() > out.size()) __builtin_trap();
    for (std::size_t i = 0; i < buf.size(); ++i) out[i] = static_cast<char>(buf[i]);
    out_len = buf.size();
    ++sent;
    return hal::IoResult::Ok;
  }
};

std::uint32_t unanswered(const LinkCounters& c) {
  return c.malformed + c.oversize + c.missing_ipoc + c.out_of_range + c.greetings + c.wrong_peer + c.rx_errors;
}

// An unsigned decimal of 1..24 characters whose value fits 64 bits.
bool ipoc_ok(std::string_view s) {
  if (s.empty() || s.size() > kMaxIpoc) return false;
  unsigned __int128 v = 0;
  for (const char ch : s) {
    if (ch < '0' || ch > '9') return false;
    v = v * 10 + static_cast<unsigned>(ch - '0');
    if (v > UINT64_MAX) return false;
  }
  return true;
}

void one(Port& port, RsiLink<Port>& link, std::span<const std::uint8_t> dg, std::uint8_t c, std::uint64_t& now) {
  switch ((c >> 2) & 3) {
    case 0: now += 4'000'000; break;
    case 1: break;
    case 2: now += 1'000'000'000; break;
    default: now += 1'000'000; break;
  }
  hal::Endpoint from = kRobot;
  if ((c & 3) == 1) from.port = 50000;
  if ((c & 3) == 2) from = kStranger;
  if ((c & 3) == 3) from.port = kRobot.port + 1;
  port.in = dg;
  port.has_in = true;
  port.from = from;
  port.sent = 0;

  static RobPacket oracle;
  oracle = RobPacket{};
  const bool fits = dg.size() <= 1536;
  const bool good = fits && from.ipv4 == kRobot.ipv4 && parse_rob(dg, oracle) == ParseError::Ok;

  const std::uint32_t before = unanswered(link.counters()), empty_before = link.counters().empty;
  const PollResult r = link.poll(now);
  const hal::IoResult sent = link.reply(SenReply{});
  if (dg.empty() && link.counters().empty != empty_before + 1) __builtin_trap();  // an empty one is counted as such
  if (good != (r.event == LinkEvent::Packet)) __builtin_trap();
  if (!good) {
    if (sent == hal::IoResult::Ok || port.sent != 0) __builtin_trap();        // no reply to a bad packet
    if (unanswered(link.counters()) != before + 1) __builtin_trap();          // counted, once
    return;
  }
  if (sent != hal::IoResult::Ok || port.sent != 1) __builtin_trap();
  if (unanswered(link.counters()) != before) __builtin_trap();
  // The reply's IPOC: exactly the packet's.
  const std::string_view reply(port.out.data(), port.out_len);
  const auto open = reply.find("<IPOC>");
  const auto close = reply.find("</IPOC>");
  if (open == std::string_view::npos || close == std::string_view::npos || close < open) __builtin_trap();
  const std::string_view echoed = reply.substr(open + 6, close - open - 6);
  if (echoed != oracle.ipoc.view() || !ipoc_ok(echoed)) __builtin_trap();
  const std::string_view in(reinterpret_cast<const char*>(dg.data()), dg.size());
  if (in.find(echoed) == std::string_view::npos) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Port port;
  static std::optional<RsiLink<Port>> link;
  static FaultLog log;
  LinkConfig cfg;
  cfg.robot = hal::Endpoint{kRobot.ipv4, 0};
  cfg.send_ak = size > 0 && (data[0] & 1) != 0;  // the reply with <AK> too, half the time
  link.emplace(port, cfg, &log);
  std::uint64_t now = 1'000'000'000;
  std::size_t start = 0;
  std::uint8_t control = 0;
  int datagrams = 0;
  for (std::size_t i = 0; i <= size && datagrams < 8; ++i) {
    if (i < size && (data[i] != 0 || i + 1 >= size)) continue;
    one(port, *link, std::span<const std::uint8_t>(data + start, i - start), control, now);
    ++datagrams;
    if (i >= size) break;
    control = data[i + 1];
    start = i + 2;
    ++i;
  }
  return 0;
}
