#include "hal/linux/udp_link.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace bf::hal {

namespace {
sockaddr_in to_sockaddr(const Endpoint& e) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(e.ipv4);
  a.sin_port = htons(e.port);
  return a;
}
}  // namespace

bool parse_ipv4(const std::string& text, std::uint32_t& out) {
  in_addr a{};
  if (inet_pton(AF_INET, text.c_str(), &a) != 1) return false;
  out = ntohl(a.s_addr);
  return true;
}

std::string format_ipv4(std::uint32_t ip) {
  char buf[INET_ADDRSTRLEN];
  const in_addr a{htonl(ip)};
  return inet_ntop(AF_INET, &a, buf, sizeof buf) ? std::string(buf) : std::string("?");
}

UdpLink::~UdpLink() { close(); }
UdpLink::UdpLink(UdpLink&& o) noexcept { *this = std::move(o); }
UdpLink& UdpLink::operator=(UdpLink&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = std::exchange(o.fd_, -1);
    local_ = o.local_;
    truncated_ = o.truncated_;
    last_errno_ = o.last_errno_;
    error_ = std::move(o.error_);
  }
  return *this;
}

void UdpLink::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool UdpLink::open(const Endpoint& at) {
  close();
  const int s = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (s < 0) {
    error_ = std::string("socket(AF_INET, SOCK_DGRAM): ") + std::strerror(errno);
    return false;
  }
  const sockaddr_in a = to_sockaddr(at);
  if (::bind(s, reinterpret_cast<const sockaddr*>(&a), sizeof a) < 0) {
    error_ = "bind " + format_ipv4(at.ipv4) + ":" + std::to_string(at.port) + ": " + std::strerror(errno);
    ::close(s);
    return false;
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  getsockname(s, reinterpret_cast<sockaddr*>(&bound), &len);
  local_ = Endpoint{ntohl(bound.sin_addr.s_addr), ntohs(bound.sin_port)};
  fd_ = s;
  error_.clear();
  return true;
}

std::int32_t UdpLink::receive(std::span<std::uint8_t> buf, Endpoint& from) {
  if (fd_ < 0) return -1;
  for (;;) {
    sockaddr_in src{};
    socklen_t slen = sizeof src;
    // MSG_TRUNC: the return value is the datagram's real length even when it was cut
    const ssize_t n = ::recvfrom(fd_, buf.data(), buf.size(), MSG_DONTWAIT | MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&src), &slen);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
      if (errno == EINTR) continue;
      // ECONNREFUSED etc. report an ICMP error for an earlier send: not a datagram, keep going
      if (errno == ECONNREFUSED || errno == EHOSTUNREACH || errno == ENETUNREACH) {
        last_errno_ = errno;
        continue;
      }
      last_errno_ = errno;
      return -1;
    }
    from = Endpoint{ntohl(src.sin_addr.s_addr), ntohs(src.sin_port)};
    if (static_cast<std::size_t>(n) > buf.size()) {
      ++truncated_;
      return -1;
    }
    if (n == 0) return kEmptyDatagram;  // 0 means "none waiting": an empty one is told apart
    return static_cast<std::int32_t>(n);
  }
}

IoResult UdpLink::send_to(std::span<const std::uint8_t> buf, const Endpoint& to) {
  if (fd_ < 0) return IoResult::Error;
  const sockaddr_in a = to_sockaddr(to);
  const ssize_t n = ::sendto(fd_, buf.data(), buf.size(), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  if (n == static_cast<ssize_t>(buf.size())) return IoResult::Ok;
  last_errno_ = n < 0 ? errno : EIO;
  if (last_errno_ == EAGAIN || last_errno_ == EWOULDBLOCK || last_errno_ == ENOBUFS) return IoResult::WouldBlock;
  return IoResult::Error;
}

}  // namespace bf::hal
