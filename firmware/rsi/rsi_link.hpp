// The firmware's end of the RSI link, over any hal::DatagramPort (UDP socket, MCU stack, virtual).
//
// Per robot cycle the cell calls poll() until it returns Packet (or Idle), computes the correction
// and calls reply() once. poll():
//   * reads at most one datagram (never blocks);
//   * a sender other than the configured robot is counted (Fault::RsiWrongPeer) and never answered
//     (robot.port == 0 accepts any source port of the robot's address; robot.ipv4 == 0 accepts
//     nobody: the robot's address must be configured);
//   * parses it; a bad packet is counted under its numbered fault and not answered (the robot
//     counts the missing answer as late, which is what its Timeout is for);
//   * a good packet or old RSI's greeting goes to the session detector (rsi_session.hpp): when it
//     opens a new session (silence, a new source port, an IPOC that went back or jumped) the
//     link restarts itself and says so in PollResult::session; the owner then restarts what
//     belongs to the session (app::restart_session: the POSCORR total);
//   * old RSI (<= 2.3) opens with a short, empty <Rob>: before the first good packet of a session
//     that is a Greeting (no reply: there is no IPOC to echo); later it is RsiMissingIpoc.
// poll(now_ns) with the owner's clock; poll() without one (the Silence rule is then skipped:
// sessions are told by source port and IPOC only).
// reply() answers the last good packet, to the address it came from, echoing its IPOC; once.
// Faults are raised into the FaultLog given (all of them are Reaction::Count) and counted here.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "firmware/faults/faults.hpp"
#include "firmware/rsi/rsi_formatter.hpp"
#include "firmware/rsi/rsi_parser.hpp"
#include "firmware/rsi/rsi_session.hpp"
#include "hal/datagram.hpp"

namespace bf::rsi {

struct LinkConfig {
  hal::Endpoint robot{};  // the robot controller's RSI address (port 0: any source port)
  SenType sen_type{};     // SENTYPE of the robot's config, default "ImFree"
  bool send_ak = false;   // also send <AK> (the robot's RECEIVE section has AK.A1..A6)
  SessionConfig session{};  // when a packet opens a new RSI session (cycle_us: the owner's cycle)
};

struct LinkCounters {
  std::uint32_t datagrams = 0;      // everything received
  std::uint32_t accepted = 0;       // good packets from the robot
  std::uint32_t replies = 0;        // replies sent
  std::uint32_t send_errors = 0;    // send_to failed (WouldBlock / Error)
  std::uint32_t rx_errors = 0;      // receive() returned -1 (socket error or datagram > buffer)
  std::uint32_t empty = 0;          // zero-length datagrams (also counted as malformed)
  std::uint32_t wrong_peer = 0;     // Fault::RsiWrongPeer
  std::uint32_t malformed = 0;      // Fault::RsiMalformed
  std::uint32_t oversize = 0;       // Fault::RsiOversize
  std::uint32_t missing_ipoc = 0;   // Fault::RsiMissingIpoc
  std::uint32_t out_of_range = 0;   // Fault::RsiOutOfRange
  std::uint32_t greetings = 0;      // old RSI's empty first packet
  std::uint32_t reply_refused = 0;  // reply() without a packet to answer, or formatting failed
  ParseError last_error = ParseError::Ok;
};

enum class LinkEvent : std::uint8_t { Idle, Packet, Rejected, WrongPeer, RxError, Greeting };

struct PollResult {
  LinkEvent event = LinkEvent::Idle;
  Fault fault = Fault::None;
  ParseError error = ParseError::Ok;
  SessionTrigger session = SessionTrigger::None;  // not None: this packet/greeting opened a session
};

template <hal::DatagramPort Port>
class RsiLink {
 public:
  RsiLink(Port& port, const LinkConfig& cfg, FaultLog* faults = nullptr) : port_(port), cfg_(cfg), faults_(faults) {}

  PollResult poll(std::uint64_t now_ns) { return poll_at(true, now_ns); }
  PollResult poll() { return poll_at(false, 0); }

  // The last good packet (valid after poll() returned Packet).
  const RobPacket& packet() const { return pkt_; }
  bool reply_pending() const { return pending_; }
  // Where the last good packet came from (the robot's address and its source port).
  const hal::Endpoint& source() const { return reply_to_; }

  hal::IoResult reply(const SenReply& r) {
    if (!pending_) {
      ++c_.reply_refused;
      return hal::IoResult::Error;
    }
    pending_ = false;
    SenReply out = r;
    out.ak_enabled = r.ak_enabled || cfg_.send_ak;
    const std::size_t n = format_sen(cfg_.sen_type, out, pkt_.ipoc, std::span<char>(tx_));
    if (n == 0) {
      ++c_.reply_refused;
      return hal::IoResult::Error;
    }
    const hal::IoResult res =
        port_.send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(tx_.data()), n), reply_to_);
    if (res == hal::IoResult::Ok) ++c_.replies;
    else ++c_.send_errors;
    return res;
  }

  // A new RSI session (RSI_ON again): old RSI's greeting is accepted once more. poll() calls it
  // when the session detector sees a new session; the owner need not.
  void restart() {
    session_accepted_ = 0;
    pending_ = false;
  }

  // The cycle may change with the cell's configuration; the session rules follow it.
  void set_session_config(const SessionConfig& s) { cfg_.session = s; }

  const SessionState& session() const { return session_; }
  const LinkCounters& counters() const { return c_; }
  const LinkConfig& config() const { return cfg_; }

 private:
  PollResult poll_at(bool has_clock, std::uint64_t now_ns) {
    hal::Endpoint from{};
    std::int32_t n = port_.receive(std::span<std::uint8_t>(rx_), from);
    if (n == hal::kNoDatagram) return {};
    ++c_.datagrams;
    if (n == hal::kEmptyDatagram) {  // parsed as what it is: an empty packet (malformed, no reply)
      ++c_.empty;
      n = 0;
    } else if (n < 0) {
      ++c_.rx_errors;
      return {LinkEvent::RxError, Fault::None, ParseError::Ok};
    }
    if (!from_robot(from)) {
      ++c_.wrong_peer;
      return raise({LinkEvent::WrongPeer, Fault::RsiWrongPeer, ParseError::Ok});
    }
    const auto len = static_cast<std::size_t>(n);
    const ParseError e = parse_rob(std::span<const std::uint8_t>(rx_.data(), len), pkt_);
    c_.last_error = e;
    SessionTrigger fresh = SessionTrigger::None;
    if (e == ParseError::Ok || e == ParseError::EmptyRob) {
      const SessionInput in{from.port, has_clock, now_ns, e == ParseError::Ok ? &pkt_.ipoc : nullptr};
      fresh = on_robot_packet(cfg_.session, session_, in);
      if (fresh != SessionTrigger::None) restart();
    }
    if (e == ParseError::Ok) {
      ++c_.accepted;
      ++session_accepted_;
      pending_ = true;
      reply_to_ = from;
      if (pkt_.has(kDelay)) on_robot_delay(session_, pkt_.delay);
      return {LinkEvent::Packet, Fault::None, e, fresh};
    }
    pending_ = false;
    if (e == ParseError::EmptyRob && session_accepted_ == 0) {
      ++c_.greetings;
      return {LinkEvent::Greeting, Fault::None, e, fresh};
    }
    const Fault f = to_fault(e);
    switch (f) {
      case Fault::RsiOversize: ++c_.oversize; break;
      case Fault::RsiMissingIpoc: ++c_.missing_ipoc; break;
      case Fault::RsiOutOfRange: ++c_.out_of_range; break;
      default: ++c_.malformed; break;
    }
    return raise({LinkEvent::Rejected, f, e});
  }

  bool from_robot(const hal::Endpoint& from) const {
    return cfg_.robot.ipv4 != 0 && from.ipv4 == cfg_.robot.ipv4 && (cfg_.robot.port == 0 || from.port == cfg_.robot.port);
  }
  PollResult raise(PollResult r) {
    if (faults_ != nullptr && r.fault != Fault::None) faults_->raise(r.fault);
    return r;
  }

  Port& port_;
  LinkConfig cfg_;
  FaultLog* faults_;
  // One byte more than an MTU-sized datagram: anything that arrives longer than kMaxPacket is
  // seen (and refused as oversize) rather than silently cut by the port.
  std::array<std::uint8_t, 1536> rx_{};
  std::array<char, kMaxReply> tx_{};
  RobPacket pkt_{};
  hal::Endpoint reply_to_{};
  std::uint32_t session_accepted_ = 0;
  SessionState session_{};
  bool pending_ = false;
  LinkCounters c_{};
};

}  // namespace bf::rsi
