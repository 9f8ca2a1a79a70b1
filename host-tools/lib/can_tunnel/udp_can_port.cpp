#include "host-tools/lib/can_tunnel/udp_can_port.hpp"

#include <poll.h>

namespace bf::cantunnel_host {

bool parse_udp_spec(const std::string& spec, hal::Endpoint& peer) {
  if (spec.rfind("udp:", 0) != 0) return false;
  const std::string rest = spec.substr(4);
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon + 1 >= rest.size()) return false;
  std::uint32_t ip = 0;
  if (!hal::parse_ipv4(rest.substr(0, colon), ip)) return false;
  const std::string port = rest.substr(colon + 1);
  if (port.find_first_not_of("0123456789") != std::string::npos || port.size() > 5) return false;
  const unsigned long p = std::stoul(port);
  if (p == 0 || p > 65535) return false;
  peer = hal::Endpoint{ip, static_cast<std::uint16_t>(p)};
  return true;
}

bool is_udp_spec(const std::string& spec) { return spec.rfind("udp:", 0) == 0; }

bool UdpCanPort::open(const std::string& spec) {
  hal::Endpoint peer;
  if (!parse_udp_spec(spec, peer)) {
    error_ = "not a udp:HOST:PORT tunnel address: '" + spec + "'";
    return false;
  }
  return open(peer);
}

bool UdpCanPort::open(const hal::Endpoint& peer, const hal::Endpoint& bind) {
  if (!link_.open(bind)) {
    error_ = link_.error();
    return false;
  }
  port_ = std::make_unique<net::CanTunnelPort<hal::UdpLink>>(link_, net::CanTunnelConfig{peer, false});
  if (port_->keepalive() != hal::IoResult::Ok) {
    error_ = "cannot send to the tunnel peer (errno " + std::to_string(link_.last_errno()) + ")";
    return false;
  }
  last_tx_ = std::chrono::steady_clock::now();
  return true;
}

hal::IoResult UdpCanPort::send(const hal::CanFrame& f) {
  const hal::IoResult r = port_->send(f);
  if (r == hal::IoResult::Ok) last_tx_ = std::chrono::steady_clock::now();
  return r;
}

// The portable port drains at most 4 datagrams per call and then says WouldBlock even when every
// one of them was filtered out: on a busy bridge (the ATI's 2 kHz of frames reaching a PLC that
// filters them away) a caller looping "until WouldBlock" stopped with its own frames still in
// the socket, fell behind and lost them to the socket buffer. Here a call goes on while the
// socket has datagrams (bounded: 64 rounds, 256 datagrams).
hal::IoResult UdpCanPort::receive(hal::CanFrame& f) {
  keepalive_if_due();
  hal::IoResult r = port_->receive(f);
  for (int round = 0; r != hal::IoResult::Ok && round < 64; ++round) {
    pollfd pf{link_.fd(), POLLIN, 0};
    if (::poll(&pf, 1, 0) <= 0) break;
    r = port_->receive(f);
  }
  return r;
}

void UdpCanPort::keepalive_if_due() {
  const auto now = std::chrono::steady_clock::now();
  if (now - last_tx_ < kKeepAlive) return;
  if (port_->keepalive() == hal::IoResult::Ok) last_tx_ = now;
}

}  // namespace bf::cantunnel_host
