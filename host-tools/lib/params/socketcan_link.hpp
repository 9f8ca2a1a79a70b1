// CanLink over SocketCAN (hal/linux SocketCanPort), waiting with poll(2).
#pragma once

#include <string>

#include "hal/linux/socketcan_port.hpp"
#include "host-tools/lib/params/can_link.hpp"

namespace bf::params::host {

class SocketCanLink : public CanLink {
 public:
  // Opens `ifname` (e.g. "vcan0", "can0"); throws std::runtime_error when it cannot.
  explicit SocketCanLink(const std::string& ifname);
  void send(const hal::CanFrame& f) override;
  bool receive(hal::CanFrame& f, int timeout_ms) override;
  std::uint64_t now_ms() const override;

 private:
  hal::SocketCanPort port_;
};

}  // namespace bf::params::host
