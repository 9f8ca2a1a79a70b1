// A CAN connection for host tools: send a frame, wait for one with a timeout. Implementations:
// SocketCAN (socketcan_link.hpp) and the in-process device (sim_device.hpp). Host-only, so an
// interface with virtual calls is fine here (the firmware uses the hal::CanPort concept).
#pragma once

#include <cstdint>

#include "hal/can.hpp"

namespace bf::params::host {

class CanLink {
 public:
  virtual ~CanLink() = default;
  virtual void send(const hal::CanFrame& f) = 0;
  // Waits up to timeout_ms for the next received frame; false on timeout.
  virtual bool receive(hal::CanFrame& f, int timeout_ms) = 0;
  // The link's clock (the virtual one for the in-process device), for overall deadlines.
  virtual std::uint64_t now_ms() const = 0;
};

}  // namespace bf::params::host
