#include "hal/linux/socketcan_port.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>
#include <vector>

namespace bf::hal {

namespace {
std::string errstr(const char* what, int e) { return std::string(what) + ": " + std::strerror(e); }

CanBusState worse(CanBusState a, CanBusState b) {
  return static_cast<std::uint8_t>(a) > static_cast<std::uint8_t>(b) ? a : b;
}
}  // namespace

SocketCanPort::~SocketCanPort() { close(); }

SocketCanPort::SocketCanPort(SocketCanPort&& o) noexcept { *this = std::move(o); }

SocketCanPort& SocketCanPort::operator=(SocketCanPort&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = std::exchange(o.fd_, -1);
    status_ = o.status_;
    kernel_drops_ = o.kernel_drops_;
    tx_ = o.tx_;
    rx_ = o.rx_;
    tx_busy_ = o.tx_busy_;
    last_errno_ = o.last_errno_;
    error_ = std::move(o.error_);
    link_ = std::move(o.link_);
  }
  return *this;
}

void SocketCanPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool SocketCanPort::open(const std::string& ifname, const Options& opt) {
  close();
  status_ = CanStatus{};
  kernel_drops_ = 0;
  if (ifname.empty() || ifname.size() >= IFNAMSIZ) {
    error_ = "bad CAN interface name '" + ifname + "'";
    return false;
  }
  const unsigned idx = if_nametoindex(ifname.c_str());
  if (idx == 0) {
    error_ = "no CAN interface '" + ifname + "' (" + std::strerror(errno) + ")";
    return false;
  }
  const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    error_ = errstr("socket(PF_CAN, SOCK_RAW, CAN_RAW)", errno);
    return false;
  }
  const int loop = opt.loopback ? 1 : 0, own = opt.receive_own ? 1 : 0, one = 1;
  const can_err_mask_t err_mask = opt.error_frames ? CAN_ERR_MASK : 0;
  if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loop, sizeof loop) < 0 ||
      setsockopt(s, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) < 0 ||
      setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0 ||
      setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) < 0) {
    error_ = errstr("setsockopt(CAN_RAW)", errno);
    ::close(s);
    return false;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(idx);
  if (::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    error_ = errstr(("bind " + ifname).c_str(), errno);
    ::close(s);
    return false;
  }
  fd_ = s;
  error_.clear();
  std::string nlerr;
  if (query_can_link(ifname, link_, nlerr) && link_.has_controller) {
    status_.state = link_.state;
    if (link_.state == CanBusState::BusOff) ++status_.bus_off_count;
    if (link_.has_counters) {
      status_.tx_errors = link_.state == CanBusState::BusOff && link_.tec < 256 ? 256 : link_.tec;
      status_.rx_errors = link_.rec;
    }
  }
  return true;
}

IoResult SocketCanPort::send(const CanFrame& f) {
  if (fd_ < 0 || f.dlc > 8) return IoResult::Error;
  if (f.extended ? f.id > CAN_EFF_MASK : f.id > CAN_SFF_MASK) return IoResult::Error;
  can_frame cf{};
  cf.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0u) | (f.rtr ? CAN_RTR_FLAG : 0u);
  cf.can_dlc = f.dlc;
  std::memcpy(cf.data, f.data.data(), f.dlc);
  const ssize_t n = ::send(fd_, &cf, sizeof cf, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof cf)) {
    ++tx_;
    return IoResult::Ok;
  }
  last_errno_ = n < 0 ? errno : EIO;
  // ENOBUFS: the interface TX queue is full (SocketCAN never blocks on it)
  if (last_errno_ == EAGAIN || last_errno_ == EWOULDBLOCK || last_errno_ == ENOBUFS) {
    ++tx_busy_;
    return IoResult::WouldBlock;
  }
  return IoResult::Error;  // ENETDOWN (interface down / bus-off without auto restart), ...
}

IoResult SocketCanPort::receive(CanFrame& f) {
  if (fd_ < 0) return IoResult::Error;
  for (;;) {
    can_frame cf{};
    iovec iov{&cf, sizeof cf};
    alignas(cmsghdr) char ctrl[CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = ctrl;
    msg.msg_controllen = sizeof ctrl;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return IoResult::WouldBlock;
      if (errno == EINTR) continue;
      last_errno_ = errno;
      return IoResult::Error;
    }
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c))
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        status_.rx_overflows += drops - kernel_drops_;  // cumulative counter, wraps mod 2^32
        kernel_drops_ = drops;
      }
    if (n != static_cast<ssize_t>(sizeof cf) || cf.can_dlc > 8) continue;  // CAN FD or junk: not ours
    if (cf.can_id & CAN_ERR_FLAG) {
      decode_error_frame(cf, status_);
      continue;
    }
    f.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
    f.rtr = (cf.can_id & CAN_RTR_FLAG) != 0;
    f.id = cf.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    f.dlc = cf.can_dlc;
    f.data = {};
    std::memcpy(f.data.data(), cf.data, cf.can_dlc);
    ++rx_;
    return IoResult::Ok;
  }
}

IoResult SocketCanPort::set_filters(std::span<const CanFilter> filters) {
  if (fd_ < 0) return IoResult::Error;
  if (filters.size() > CAN_RAW_FILTER_MAX) return IoResult::Error;
  std::vector<can_filter> k;
  k.reserve(filters.empty() ? 1 : filters.size());
  // The contract compares identifier bits only, so the EFF/RTR flag bits stay out of the mask:
  // an 11-bit filter then also matches a 29-bit frame whose low bits agree, as in hal/virtual.
  for (const auto& flt : filters) k.push_back(can_filter{flt.id & CAN_EFF_MASK, flt.mask & CAN_EFF_MASK});
  if (filters.empty()) k.push_back(can_filter{0, 0});  // accept everything
  if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, k.data(), static_cast<socklen_t>(k.size() * sizeof(can_filter))) < 0) {
    last_errno_ = errno;
    return IoResult::Error;
  }
  return IoResult::Ok;
}

void SocketCanPort::decode_error_frame(const can_frame& ef, CanStatus& st) {
  ++st.error_frames;
  const canid_t cls = ef.can_id & CAN_ERR_MASK;
  CanBusState s = st.state;
  if (cls & CAN_ERR_RESTARTED) s = CanBusState::ErrorActive;
  if (cls & CAN_ERR_CRTL) {
    const std::uint8_t c = ef.data[1];
    if (c & CAN_ERR_CRTL_ACTIVE) s = CanBusState::ErrorActive;
    if (s != CanBusState::BusOff) {
      if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) s = worse(s, CanBusState::ErrorWarning);
      if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) s = worse(s, CanBusState::ErrorPassive);
    }
    if (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) ++st.rx_overflows;
  }
  if (cls & CAN_ERR_BUSOFF) s = CanBusState::BusOff;
  if (s == CanBusState::BusOff && st.state != CanBusState::BusOff) ++st.bus_off_count;
  st.state = s;
  // Counters: drivers set CAN_ERR_CNT (Linux >= 5.x) when data[6..7] hold TEC/REC.
  if (cls & CAN_ERR_CNT) {
    st.tx_errors = ef.data[6];
    st.rx_errors = ef.data[7];
  } else if (s == CanBusState::ErrorActive && (cls & (CAN_ERR_RESTARTED))) {
    st.tx_errors = 0;
    st.rx_errors = 0;
  }
  if (s == CanBusState::BusOff && st.tx_errors < 256) st.tx_errors = 256;  // TEC > 255 by definition
}

}  // namespace bf::hal
