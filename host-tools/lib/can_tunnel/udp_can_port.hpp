// The host's end of the CAN tunnel (firmware/net/can_tunnel*.hpp): a hal::CanPort over a UDP
// socket talking to one peer, the emulated board's port forward or a `beltforce can-bridge`.
// It is the firmware's CanTunnelPort on hal::UdpLink; this class only owns the socket, names the
// peer with a "udp:HOST:PORT" spelling and keeps the peer informed of our address: a keep-alive
// datagram at open() and whenever 1 s passed without a datagram from us (a bridge forgets silent
// clients after 5 s; see can_bridge.hpp).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "firmware/net/can_tunnel_port.hpp"
#include "hal/can.hpp"
#include "hal/linux/udp_link.hpp"

namespace bf::cantunnel_host {

// "udp:HOST:PORT" with HOST a dotted quad -> true and the endpoint; false for any other text
// (a SocketCAN interface name, for the callers that accept both).
bool parse_udp_spec(const std::string& spec, hal::Endpoint& peer);
bool is_udp_spec(const std::string& spec);

class UdpCanPort {
 public:
  static constexpr auto kKeepAlive = std::chrono::milliseconds(1000);

  // Binds a UDP socket (bind: 0.0.0.0:0 = any free port) and greets `peer`. false + error().
  bool open(const hal::Endpoint& peer, const hal::Endpoint& bind = {});
  bool open(const std::string& spec);
  int fd() const { return link_.fd(); }
  const std::string& error() const { return error_; }

  hal::IoResult send(const hal::CanFrame& f);
  hal::IoResult receive(hal::CanFrame& f);
  hal::IoResult set_filters(std::span<const hal::CanFilter> filters) { return port_->set_filters(filters); }
  hal::CanStatus status() const { return port_->status(); }
  // Asks the bridge to put the bus in this state (tests' fault injection; can_bridge.hpp).
  hal::IoResult report_bus_state(hal::CanBusState s) {
    using B = net::cantunnel::BusState;
    return port_->request_bus_state(s == hal::CanBusState::BusOff         ? B::BusOff
                                    : s == hal::CanBusState::ErrorPassive ? B::ErrorPassive
                                                                          : B::ErrorActive);
  }
  const net::CanTunnelCounters& counters() const { return port_->counters(); }
  const net::cantunnel::SeqTracker& sequence() const { return port_->sequence(); }

 private:
  void keepalive_if_due();
  hal::UdpLink link_;
  std::unique_ptr<net::CanTunnelPort<hal::UdpLink>> port_;  // refers to link_: this object stays put
  std::chrono::steady_clock::time_point last_tx_{};
  std::string error_;
};
static_assert(hal::CanPort<UdpCanPort>);

}  // namespace bf::cantunnel_host
