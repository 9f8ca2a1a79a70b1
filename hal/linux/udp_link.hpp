// UDP socket implementing bf::hal::DatagramPort (the KUKA RSI link on Linux).
// Non-blocking; fd() is for the caller's epoll loop. A datagram that does not fit the caller's
// buffer is dropped whole (MSG_TRUNC tells its real size) and reported as -1. Every sender is
// reported: the allowed-peer check belongs to firmware/rsi.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "hal/datagram.hpp"

namespace bf::hal {

class UdpLink {
 public:
  UdpLink() = default;
  ~UdpLink();
  UdpLink(const UdpLink&) = delete;
  UdpLink& operator=(const UdpLink&) = delete;
  UdpLink(UdpLink&& o) noexcept;
  UdpLink& operator=(UdpLink&& o) noexcept;

  // Binds to `at` (ipv4 0 = any address, port 0 = a free port). Sets error() on failure.
  bool open(const Endpoint& at);
  void close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  Endpoint local() const { return local_; }  // the bound address (port resolved when 0 was asked)
  const std::string& error() const { return error_; }

  std::int32_t receive(std::span<std::uint8_t> buf, Endpoint& from);
  IoResult send_to(std::span<const std::uint8_t> buf, const Endpoint& to);

  std::uint64_t truncated() const { return truncated_; }  // datagrams dropped as too large
  int last_errno() const { return last_errno_; }

 private:
  int fd_ = -1;
  Endpoint local_{};
  std::uint64_t truncated_ = 0;
  int last_errno_ = 0;
  std::string error_;
};
static_assert(DatagramPort<UdpLink>);

// "a.b.c.d" -> host-order IPv4; false when not a dotted quad.
bool parse_ipv4(const std::string& text, std::uint32_t& out);
std::string format_ipv4(std::uint32_t ip);

}  // namespace bf::hal
