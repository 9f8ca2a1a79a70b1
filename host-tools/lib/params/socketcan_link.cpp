#include "host-tools/lib/params/socketcan_link.hpp"

#include <poll.h>

#include <chrono>
#include <stdexcept>

namespace bf::params::host {

SocketCanLink::SocketCanLink(const std::string& ifname) {
  hal::SocketCanPort::Options opt;
  opt.error_frames = false;
  if (!port_.open(ifname, opt)) throw std::runtime_error("cannot open CAN interface '" + ifname + "': " + port_.error());
}

void SocketCanLink::send(const hal::CanFrame& f) {
  for (int tries = 0; tries < 100; ++tries) {
    const hal::IoResult r = port_.send(f);
    if (r == hal::IoResult::Ok) return;
    if (r == hal::IoResult::Error) break;
    ::poll(nullptr, 0, 1);  // TX queue full: wait a millisecond
  }
  throw std::runtime_error("CAN send failed (errno " + std::to_string(port_.last_errno()) + ")");
}

bool SocketCanLink::receive(hal::CanFrame& f, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    if (port_.receive(f) == hal::IoResult::Ok) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
    if (left <= 0) return false;
    pollfd p{port_.fd(), POLLIN, 0};
    ::poll(&p, 1, static_cast<int>(left));
  }
}

}  // namespace bf::params::host

namespace bf::params::host {
std::uint64_t SocketCanLink::now_ms() const {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}
}  // namespace bf::params::host
