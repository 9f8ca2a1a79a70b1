#include "hal/linux/can_netlink.hpp"

#include <linux/can/netlink.h>
#include <linux/if_link.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace bf::hal {

namespace {
// Walks the attributes of one level; calls f(type, payload, length) for each.
template <class F>
void for_each_attr(const void* data, std::size_t len, F f) {
  auto* rta = static_cast<const rtattr*>(data);
  auto left = static_cast<int>(len);
  for (; RTA_OK(rta, left); rta = RTA_NEXT(rta, left))
    f(static_cast<unsigned short>(rta->rta_type & ~NLA_F_NESTED), RTA_DATA(rta), static_cast<std::size_t>(RTA_PAYLOAD(rta)));
}
}  // namespace

bool query_can_link(const std::string& ifname, CanLinkInfo& out, std::string& error) {
  out = CanLinkInfo{};
  const unsigned idx = if_nametoindex(ifname.c_str());
  if (idx == 0) {
    error = "no interface '" + ifname + "'";
    return false;
  }
  out.found = true;
  const int fd = ::socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  if (fd < 0) {
    error = std::string("netlink socket: ") + std::strerror(errno);
    return false;
  }
  struct {
    nlmsghdr h;
    ifinfomsg i;
  } req{};
  req.h.nlmsg_len = NLMSG_LENGTH(sizeof(ifinfomsg));
  req.h.nlmsg_type = RTM_GETLINK;
  req.h.nlmsg_flags = NLM_F_REQUEST;
  req.h.nlmsg_seq = 1;
  req.i.ifi_family = AF_UNSPEC;
  req.i.ifi_index = static_cast<int>(idx);
  sockaddr_nl sa{};
  sa.nl_family = AF_NETLINK;
  timeval tv{1, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  if (::sendto(fd, &req, req.h.nlmsg_len, 0, reinterpret_cast<sockaddr*>(&sa), sizeof sa) < 0) {
    error = std::string("netlink sendto: ") + std::strerror(errno);
    ::close(fd);
    return false;
  }
  alignas(nlmsghdr) char buf[16384];
  const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
  ::close(fd);
  if (n < 0) {
    error = std::string("netlink recv: ") + std::strerror(errno);
    return false;
  }
  auto* h = reinterpret_cast<nlmsghdr*>(buf);
  auto left = static_cast<unsigned>(n);
  for (; NLMSG_OK(h, left); h = NLMSG_NEXT(h, left)) {
    if (h->nlmsg_type == NLMSG_ERROR) {
      error = std::string("RTM_GETLINK: ") + std::strerror(-static_cast<nlmsgerr*>(NLMSG_DATA(h))->error);
      return false;
    }
    if (h->nlmsg_type != RTM_NEWLINK) continue;
    auto* ifi = static_cast<ifinfomsg*>(NLMSG_DATA(h));
    out.up = (ifi->ifi_flags & IFF_UP) != 0;
    for_each_attr(IFLA_RTA(ifi), IFLA_PAYLOAD(h), [&](unsigned short t, const void* p, std::size_t l) {
      if (t != IFLA_LINKINFO) return;
      for_each_attr(p, l, [&](unsigned short t2, const void* p2, std::size_t l2) {
        if (t2 == IFLA_INFO_KIND) out.kind.assign(static_cast<const char*>(p2), strnlen(static_cast<const char*>(p2), l2));
        if (t2 != IFLA_INFO_DATA) return;
        for_each_attr(p2, l2, [&](unsigned short t3, const void* p3, std::size_t l3) {
          if (t3 == IFLA_CAN_STATE && l3 >= sizeof(std::uint32_t)) {
            std::uint32_t s = 0;
            std::memcpy(&s, p3, sizeof s);
            out.has_controller = true;
            switch (s) {
              case CAN_STATE_ERROR_WARNING: out.state = CanBusState::ErrorWarning; break;
              case CAN_STATE_ERROR_PASSIVE: out.state = CanBusState::ErrorPassive; break;
              case CAN_STATE_BUS_OFF: out.state = CanBusState::BusOff; break;
              case CAN_STATE_STOPPED:
              case CAN_STATE_SLEEPING: out.stopped = true; break;
              default: out.state = CanBusState::ErrorActive; break;
            }
          } else if (t3 == IFLA_CAN_BERR_COUNTER && l3 >= sizeof(can_berr_counter)) {
            can_berr_counter c{};
            std::memcpy(&c, p3, sizeof c);
            out.has_counters = true;
            out.tec = c.txerr;
            out.rec = c.rxerr;
          } else if (t3 == IFLA_CAN_BITTIMING && l3 >= sizeof(can_bittiming)) {
            can_bittiming bt{};
            std::memcpy(&bt, p3, sizeof bt);
            out.bitrate = bt.bitrate;
          }
        });
      });
    });
    return true;
  }
  error = "RTM_GETLINK: no answer for '" + ifname + "'";
  return false;
}

}  // namespace bf::hal
