#include "firmware/rsi/rsi_session.hpp"

namespace bf::rsi {

bool ipoc_value(const Ipoc& ipoc, std::uint64_t& out) {
  const std::string_view t = ipoc.view();
  if (t.empty() || t.size() > 19) return false;  // 19 digits always fit a uint64
  std::uint64_t v = 0;
  for (char c : t) {
    if (c < '0' || c > '9') return false;
    v = v * 10u + static_cast<std::uint64_t>(c - '0');
  }
  out = v;
  return true;
}

bool valid(const SessionConfig& cfg) {
  constexpr std::uint32_t kMaxCycles = 1'000'000;
  return cfg.cycle_us > 0 && cfg.gap_cycles <= kMaxCycles && cfg.jump_cycles <= kMaxCycles &&
         cfg.reorder_cycles <= kMaxCycles;
}

bool silent_too_long(const SessionConfig& cfg, const SessionState& s, std::uint64_t now_ns) {
  if (!s.active || now_ns < s.last_ns) return false;
  return now_ns - s.last_ns > std::uint64_t{cfg.gap_cycles} * cfg.cycle_us * 1000u;
}

namespace {

// IPOC units per cycle: IPOC counts milliseconds (see the header). A sub-millisecond cycle would
// give 0: then one unit per cycle, the conservative reading (limits in units are not smaller).
std::uint64_t ipoc_per_cycle(const SessionConfig& cfg) {
  const std::uint64_t u = cfg.cycle_us / 1000u;
  return u == 0 ? 1 : u;
}

SessionTrigger decide(const SessionConfig& cfg, const SessionState& s, const SessionInput& in, bool have_ipoc,
                      std::uint64_t ipoc, SessionCounters& n) {
  if (!s.active) return SessionTrigger::First;
  if (in.has_clock && silent_too_long(cfg, s, in.now_ns)) return SessionTrigger::Silence;
  if (in.source_port != s.port) return SessionTrigger::SourcePort;
  if (!cfg.use_ipoc || s.ipoc_untrusted || !have_ipoc || !s.have_ipoc) return SessionTrigger::None;
  const std::uint64_t unit = ipoc_per_cycle(cfg);
  if (ipoc < s.last_ipoc) {
    if (s.last_ipoc - ipoc > std::uint64_t{cfg.reorder_cycles} * unit) return SessionTrigger::IpocBack;
    ++n.ipoc_reordered;
    return SessionTrigger::None;
  }
  if (ipoc - s.last_ipoc > std::uint64_t{cfg.jump_cycles} * unit) return SessionTrigger::IpocJump;
  return SessionTrigger::None;
}

}  // namespace

SessionTrigger on_robot_packet(const SessionConfig& cfg, SessionState& s, const SessionInput& in) {
  std::uint64_t ipoc = 0;
  const bool have_ipoc = in.ipoc != nullptr && ipoc_value(*in.ipoc, ipoc);
  if (in.ipoc != nullptr && !have_ipoc) ++s.n.ipoc_opaque;
  SessionTrigger t = decide(cfg, s, in, have_ipoc, ipoc, s.n);
  if (t == SessionTrigger::IpocJump && s.last_was_jump) {  // see the header: the units are wrong
    s.ipoc_untrusted = true;
    t = SessionTrigger::None;
  }
  if (have_ipoc) s.last_was_jump = t == SessionTrigger::IpocJump;
  if (t != SessionTrigger::None) {
    if (s.active) s.delay_done += s.delay;
    s.delay = 0;
    s.have_ipoc = false;
    s.port = in.source_port;
    ++s.n.sessions;
    switch (t) {
      case SessionTrigger::Silence: ++s.n.silence; break;
      case SessionTrigger::SourcePort: ++s.n.source_port; break;
      case SessionTrigger::IpocBack: ++s.n.ipoc_back; break;
      case SessionTrigger::IpocJump: ++s.n.ipoc_jump; break;
      default: break;
    }
  }
  s.active = true;
  if (in.has_clock) s.last_ns = in.now_ns;
  if (have_ipoc && (!s.have_ipoc || ipoc > s.last_ipoc)) {
    s.last_ipoc = ipoc;
    s.have_ipoc = true;
  }
  return t;
}

}  // namespace bf::rsi
