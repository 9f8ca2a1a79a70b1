#include "host-tools/lib/can_tunnel/can_bridge.hpp"

#include <poll.h>

#include <array>

namespace bf::cantunnel_host {

namespace ct = net::cantunnel;

bool CanBridge::open(const BridgeOptions& o) {
  o_ = o;
  if (!link_.open(o.listen)) {
    error_ = link_.error();
    return false;
  }
  members_.clear();
  for (const auto& p : o.peers) {
    Member m;
    m.ep = p;
    m.fixed = true;
    members_.push_back(m);
  }
  housekeeping();
  return true;
}

void CanBridge::run_once(int timeout_ms) {
  pollfd p{link_.fd(), POLLIN, 0};
  ::poll(&p, 1, timeout_ms);
  std::array<std::uint8_t, ct::kMaxDatagram> buf{};
  for (int budget = 64; budget > 0; --budget) {
    hal::Endpoint from;
    const std::int32_t n = link_.receive(buf, from);
    if (n == 0) break;
    if (n < 0) {  // larger than any valid datagram, or empty
      ++st_.malformed;
      continue;
    }
    on_datagram(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), from);
  }
  housekeeping();
}

void CanBridge::on_datagram(std::span<const std::uint8_t> d, const hal::Endpoint& from) {
  ct::Header h;
  std::array<hal::CanFrame, ct::kMaxFrames> frames{};
  if (ct::decode(d, h, frames) != ct::Malformed::None) {
    ++st_.malformed;
    return;
  }
  Member* src = nullptr;
  for (auto& m : members_)
    if (m.ep == from) src = &m;
  if (src == nullptr) {
    Member m;
    m.ep = from;
    members_.push_back(m);
    src = &members_.back();
    ++st_.clients_joined;
  }
  src->last_rx = Clock::now();
  const std::uint32_t lost0 = src->rx_seq.lost;
  if (src->rx_seq.check(h) == ct::SeqTracker::Verdict::Stale) {
    ++st_.stale;
    return;
  }
  st_.lost += src->rx_seq.lost - lost0;
  ++st_.rx_datagrams;
  if (const ct::BusState b = ct::bus_state_of(h.flags); b != ct::BusState::NotReported && !src->fixed && b != bus_state_) {
    bus_state_ = b;  // a client put the bus in this state: every member hears it from now on
    ++st_.bus_state_changes;
    for (auto& m : members_)
      if (!(m.ep == from)) send_to(m, {});  // at once, not at the next keep-alive
  }
  st_.rx_frames += h.count;
  if (h.count == 0) return;
  const hal::Endpoint src_ep = from;  // members_ may not move below, but keep the key, not the pointer
  for (auto& m : members_)
    if (!(m.ep == src_ep)) send_to(m, std::span<const hal::CanFrame>(frames.data(), h.count));
}

void CanBridge::send_to(Member& m, std::span<const hal::CanFrame> frames) {
  ct::Header h;
  h.seq = m.tx_seq;
  h.flags = ct::with_bus_state(m.started ? 0 : ct::kFlagSessionStart, bus_state_);
  std::array<std::uint8_t, ct::kMaxDatagram> out{};
  const std::size_t n = ct::encode(h, frames, out);
  if (n == 0) {
    ++st_.tx_errors;
    return;
  }
  ++m.tx_count;
  if (m.fixed && o_.lose_every != 0 && m.tx_count % o_.lose_every == 0) {
    ++st_.injected_losses;  // "sent" and lost on the way: its sequence number is used up
    ++m.tx_seq;
    m.started = true;
    return;
  }
  if (link_.send_to(std::span<const std::uint8_t>(out.data(), n), m.ep) != hal::IoResult::Ok) {
    ++st_.tx_errors;
    return;
  }
  ++m.tx_seq;
  m.started = true;
  ++st_.tx_datagrams;
  st_.tx_frames += frames.size();
}

void CanBridge::housekeeping() {
  const auto now = Clock::now();
  if (now - last_keepalive_ >= std::chrono::milliseconds(o_.keepalive_ms)) {
    last_keepalive_ = now;
    for (auto& m : members_) {
      if (!m.fixed) continue;
      // A keep-alive is never "lost" by the injection: it carries no frame to lose.
      // The sequence advances only when the datagram left, so a refused send (nobody listening
      // yet) is not counted as a loss by the board.
      ct::Header h;
      h.seq = m.tx_seq;
      h.flags = ct::with_bus_state(m.started ? 0 : ct::kFlagSessionStart, bus_state_);
      std::array<std::uint8_t, ct::kHeader> out{};
      if (ct::encode(h, {}, out) == ct::kHeader && link_.send_to(out, m.ep) == hal::IoResult::Ok) {
        m.started = true;
        ++m.tx_seq;
      }
    }
  }
  const auto expiry = std::chrono::milliseconds(o_.client_expiry_ms);
  for (std::size_t i = 0; i < members_.size();) {
    if (!members_[i].fixed && now - members_[i].last_rx > expiry) {
      members_.erase(members_.begin() + static_cast<std::ptrdiff_t>(i));
      ++st_.clients_expired;
    } else {
      ++i;
    }
  }
}

std::string CanBridge::describe() const {
  std::string s;
  for (const auto& m : members_) {
    if (!s.empty()) s += ", ";
    s += hal::format_ipv4(m.ep.ipv4) + ":" + std::to_string(m.ep.port) + (m.fixed ? " (peer)" : "");
  }
  return s;
}

}  // namespace bf::cantunnel_host
