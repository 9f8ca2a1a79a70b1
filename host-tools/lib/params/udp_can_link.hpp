// CanLink over the CAN tunnel (host-tools/lib/can_tunnel/udp_can_port.hpp), waiting with
// poll(2): `--can udp:HOST:PORT` reaches the emulated board or a `beltforce can-bridge`.
// open_can_link() picks this or SocketCAN from the spelling of the interface.
#pragma once

#include <memory>
#include <string>

#include "host-tools/lib/can_tunnel/udp_can_port.hpp"
#include "host-tools/lib/params/can_link.hpp"

namespace bf::params::host {

class UdpCanLink : public CanLink {
 public:
  // spec "udp:HOST:PORT"; throws std::runtime_error when the socket cannot be opened.
  explicit UdpCanLink(const std::string& spec);
  void send(const hal::CanFrame& f) override;
  bool receive(hal::CanFrame& f, int timeout_ms) override;
  std::uint64_t now_ms() const override;

 private:
  cantunnel_host::UdpCanPort port_;
};

// "udp:HOST:PORT" -> UdpCanLink, anything else -> SocketCanLink (an interface name).
std::unique_ptr<CanLink> open_can_link(const std::string& spec);

}  // namespace bf::params::host
