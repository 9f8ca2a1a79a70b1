// When does a robot packet open a new RSI session? (pure: Config + State, time is the caller's)
//
// The robot ends a session with RSI_OFF (or stops RSI on a fault, e.g. after Timeout late cycles)
// and opens the next with RSI_ON: a new RSI context, a new socket (usually a new source port), a
// new POSCORR total at zero and a <Delay D> counter at zero. Nothing in the packets says "new".
// A good packet (or old RSI's greeting) from the configured robot address opens a new session on
// the first of these that holds, checked in this order:
//   First        the first packet ever;
//   Silence      nothing from the robot for more than gap_cycles cycles (the caller has a clock);
//   SourcePort   the robot's source port changed (its address is fixed by configuration, packets
//                from another address never reach this: the link rejects them as RsiWrongPeer);
//   IpocBack     IPOC went backwards by more than reorder_cycles cycles;
//   IpocJump     IPOC went forward by more than jump_cycles cycles.
// IPOC: docs/rsi.md treats it as an opaque token to echo. What it counts is not documented in
// the sources we have: the open-source robot simulators (ros-industrial kuka_rsi_simulator,
// `ipoc += cycle_time` with cycle_time = 4) and our emulator advance it by the cycle in ms, i.e.
// a millisecond clock of the controller. So: ipoc_per_cycle = cycle_us / 1000 units. An IPOC
// that is not a plain decimal (<= 19 digits) is not compared (the IPOC rules skip that packet);
// use_ipoc = false turns both IPOC rules off for a controller whose IPOC counts otherwise.
// Safety net for an IPOC finer than ms (every packet would be a "jump", every packet a new
// session, the POSCORR total zeroed each cycle): two IpocJumps on consecutive packets mean the
// units are wrong; the second opens nothing and the IPOC rules stay off (ipoc_untrusted).
//
// Why a new session matters: the robot's POSCORR total restarts at 0 with RSI_ON, so the
// firmware's copy (rsi::LimiterState) must restart with it (app::restart_session), and old RSI's
// greeting is accepted once more (RsiLink::restart()).
// Why the defaults are 100 cycles: a running session cannot be silent for longer than the
// robot's Timeout (100 late cycles by default, then it stops RSI), so neither a silence nor an
// IPOC advance of more than 100 cycles happens inside one session. A false "new session" is
// the unsafe error (the firmware's total is zeroed while the robot's is not: the limits drift),
// a missed one the safe error (the firmware's total is too large: it clips early). Raise both
// limits to at least the robot's Timeout if it is configured higher (CAN parameters 0x2504
// gap_cycles, 0x2505 jump_cycles, 0x2506 use_ipoc; firmware/params/param_table.hpp).
#pragma once

#include <cstdint>

#include "firmware/rsi/rsi_packet.hpp"

namespace bf::rsi {

struct SessionConfig {
  std::uint32_t cycle_us = 4000;      // the RSI cycle (4000 IPO_FAST, 12000 IPO)
  std::uint32_t gap_cycles = 100;     // Silence: more than this many cycles without a packet
  std::uint32_t jump_cycles = 100;    // IpocJump: IPOC advanced by more than this many cycles
  std::uint32_t reorder_cycles = 2;   // IPOC back by up to this many cycles: a reordered packet
  bool use_ipoc = true;               // IPOC counts ms of the controller's clock (see above)
};

enum class SessionTrigger : std::uint8_t { None, First, Silence, SourcePort, IpocBack, IpocJump };

struct SessionCounters {
  std::uint32_t sessions = 0;  // sessions opened (the first one included)
  std::uint32_t silence = 0, source_port = 0, ipoc_back = 0, ipoc_jump = 0;  // per trigger
  std::uint32_t ipoc_reordered = 0;  // IPOC back within reorder_cycles (same session)
  std::uint32_t ipoc_opaque = 0;     // IPOC not a plain decimal: not compared
};

struct SessionState {
  bool active = false;            // a packet was seen
  std::uint64_t last_ns = 0;      // when the last packet was seen (caller's clock)
  std::uint16_t port = 0;         // the robot's source port this session
  bool have_ipoc = false;         // last_ipoc is valid (a decimal IPOC seen this session)
  std::uint64_t last_ipoc = 0;    // the highest IPOC seen this session
  std::uint32_t delay = 0;        // the robot's <Delay D> this session (cumulative within it)
  std::uint32_t delay_done = 0;   // summed over the finished sessions
  bool last_was_jump = false;     // the previous packet opened its session by IpocJump
  bool ipoc_untrusted = false;    // two jumps in a row: the IPOC rules are off from then on
  SessionCounters n{};
};

// The caller's knowledge of the packet.
struct SessionInput {
  std::uint16_t source_port = 0;
  bool has_clock = false;         // now_ns is meaningful (false: the Silence rule is skipped)
  std::uint64_t now_ns = 0;
  const Ipoc* ipoc = nullptr;     // nullptr: no IPOC (old RSI's greeting)
};

// A good robot packet (or greeting): decides and records. Returns the trigger that opened a new
// session, or None. On a new session the Delay of the finished one is added to delay_done.
SessionTrigger on_robot_packet(const SessionConfig& cfg, SessionState& s, const SessionInput& in);

// The robot's <Delay D> of the last packet (cumulative since its RSI_ON).
inline void on_robot_delay(SessionState& s, std::uint32_t d) { s.delay = d; }
inline std::uint32_t delay_total(const SessionState& s) { return s.delay_done + s.delay; }

// IPOC as a decimal number: false (out unchanged) unless 1..19 digits and nothing else.
bool ipoc_value(const Ipoc& ipoc, std::uint64_t& out);

// Silence longer than the gap at now_ns (for a caller that checks between packets).
bool silent_too_long(const SessionConfig& cfg, const SessionState& s, std::uint64_t now_ns);

// cfg.cycle_us must be > 0 and the cycle counts must fit (gap and jump <= 1,000,000 cycles).
bool valid(const SessionConfig& cfg);

}  // namespace bf::rsi
