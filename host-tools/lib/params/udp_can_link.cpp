#include "host-tools/lib/params/udp_can_link.hpp"

#include <poll.h>

#include <chrono>
#include <stdexcept>

#include "host-tools/lib/params/socketcan_link.hpp"

namespace bf::params::host {

UdpCanLink::UdpCanLink(const std::string& spec) {
  if (!port_.open(spec)) throw std::runtime_error("cannot open CAN tunnel '" + spec + "': " + port_.error());
}

void UdpCanLink::send(const hal::CanFrame& f) {
  if (port_.send(f) != hal::IoResult::Ok) throw std::runtime_error("CAN tunnel send failed");
}

bool UdpCanLink::receive(hal::CanFrame& f, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    if (port_.receive(f) == hal::IoResult::Ok) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
    if (left <= 0) return false;
    pollfd p{port_.fd(), POLLIN, 0};
    // At most the keep-alive period, so a long wait still greets the peer (receive() does it).
    ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 500)));
  }
}

std::uint64_t UdpCanLink::now_ms() const {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

std::unique_ptr<CanLink> open_can_link(const std::string& spec) {
  if (cantunnel_host::is_udp_spec(spec)) return std::make_unique<UdpCanLink>(spec);
  return std::make_unique<SocketCanLink>(spec);
}

}  // namespace bf::params::host
