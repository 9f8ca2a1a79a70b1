// A small virtual CAN bus on the host made of CAN tunnel peers (firmware/net/can_tunnel.hpp):
// every frame a member sends reaches every other member, as on a bus (not echoed to its sender).
// Members:
//   fixed peers (--peer HOST:PORT): the emulated board behind QEMU's UDP port forward. Greeted
//     with a keep-alive every keepalive_ms, so the board learns the bridge as its peer and answers
//     it; never forgotten.
//   clients: any address that sends a well-formed datagram to the listen socket (beltforce param,
//     beltforce sim sensor, ... with --can udp:LISTEN). Forgotten after client_expiry_ms without
//     a datagram (their UdpCanPort greets every second).
// Malformed datagrams are counted and dropped and do not make their sender a member. Each
// member's sequence is checked (lost/stale counted, stale dropped); towards each member the
// bridge numbers its own datagrams.
// Bus state: the bridge is the bus, so it reports the bus state (the flags' field) on every
// datagram it sends once a client has set one (a client's datagram carrying a state: a test's
// fault injection, e.g. `beltforce sim cell --fault-after S can-bus-off`); 0 until then.
// Loss injection for tests: lose_every = N drops every Nth datagram towards the fixed peers after
// taking its sequence number, as a lossy link would (0 = off).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/net/can_tunnel.hpp"
#include "hal/linux/udp_link.hpp"

namespace bf::cantunnel_host {

struct BridgeOptions {
  hal::Endpoint listen{0x7F000001, 0};
  std::vector<hal::Endpoint> peers;
  int keepalive_ms = 500;
  int client_expiry_ms = 5000;
  std::uint32_t lose_every = 0;
};

struct BridgeStats {
  std::uint64_t rx_datagrams = 0, rx_frames = 0, malformed = 0, stale = 0, lost = 0;
  std::uint64_t tx_datagrams = 0, tx_frames = 0, tx_errors = 0, injected_losses = 0;
  std::uint64_t clients_joined = 0, clients_expired = 0;
  std::uint64_t bus_state_changes = 0;
};

class CanBridge {
 public:
  bool open(const BridgeOptions& o);
  const std::string& error() const { return error_; }
  hal::Endpoint local() const { return link_.local(); }
  // Waits up to timeout_ms for datagrams and forwards them; greets and expires members.
  void run_once(int timeout_ms);
  const BridgeStats& stats() const { return st_; }
  std::size_t members() const { return members_.size(); }
  net::cantunnel::BusState bus_state() const { return bus_state_; }
  std::string describe() const;

 private:
  using Clock = std::chrono::steady_clock;
  struct Member {
    hal::Endpoint ep;
    bool fixed = false;
    net::cantunnel::SeqTracker rx_seq;
    std::uint16_t tx_seq = 0;
    bool started = false;
    Clock::time_point last_rx{};
    std::uint64_t tx_count = 0;
  };
  void on_datagram(std::span<const std::uint8_t> d, const hal::Endpoint& from);
  void send_to(Member& m, std::span<const hal::CanFrame> frames);
  void housekeeping();

  BridgeOptions o_;
  hal::UdpLink link_;
  std::vector<Member> members_;
  Clock::time_point last_keepalive_{};
  BridgeStats st_{};
  net::cantunnel::BusState bus_state_ = net::cantunnel::BusState::NotReported;
  std::string error_;
};

}  // namespace bf::cantunnel_host
