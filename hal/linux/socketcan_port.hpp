// SocketCAN CAN_RAW port implementing bf::hal::CanPort (host and the Linux-RT board).
//   - non-blocking socket; fd() is for the caller's epoll loop
//   - acceptance filters go to the kernel (CAN_RAW_FILTER), so unwanted frames never wake us
//   - error frames are enabled (CAN_RAW_ERR_FILTER) and decoded into CanStatus: bus-off, restart,
//     controller warning/passive/active, controller overflows, TEC/REC from data[6..7]
//     (linux/can/error.h); they are never handed to the caller as data frames
//   - open() seeds the status from the kernel (rtnetlink: state, TEC/REC of a real controller;
//     can_netlink.hpp), since error frames only report later transitions; link() keeps what it saw
//   - socket receive-queue drops are counted from SO_RXQ_OVFL into CanStatus::rx_overflows; the
//     kernel attaches its drop counter to the next frame it queues, so a drop becomes visible
//     when the following frame is received
// Classic CAN only (the ATI NETCANOEM is classic CAN, 11-bit IDs).
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "hal/can.hpp"
#include "hal/linux/can_netlink.hpp"

struct can_frame;

namespace bf::hal {

class SocketCanPort {
 public:
  struct Options {
    bool loopback = true;            // other sockets on this host (candump) see what we send
    bool receive_own = false;        // our own frames come back to us (tests, round-trip timing)
    bool error_frames = true;        // subscribe to every error class
  };

  SocketCanPort() = default;
  ~SocketCanPort();
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;
  SocketCanPort(SocketCanPort&& o) noexcept;
  SocketCanPort& operator=(SocketCanPort&& o) noexcept;

  // Opens and binds to interface `ifname`. On failure returns false and sets error().
  bool open(const std::string& ifname, const Options& opt);
  bool open(const std::string& ifname) { return open(ifname, Options{}); }
  void close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const std::string& error() const { return error_; }
  const CanLinkInfo& link() const { return link_; }  // as found by open()

  IoResult send(const CanFrame& f);
  IoResult receive(CanFrame& f);
  IoResult set_filters(std::span<const CanFilter> filters);
  CanStatus status() const { return status_; }

  // Decodes one SocketCAN error frame into `st` (exposed for tests; receive() calls it).
  static void decode_error_frame(const ::can_frame& ef, CanStatus& st);

  // Counters beyond the contract, for the daemon's diagnostics.
  std::uint64_t frames_sent() const { return tx_; }
  std::uint64_t frames_received() const { return rx_; }
  std::uint64_t tx_would_block() const { return tx_busy_; }
  int last_errno() const { return last_errno_; }

 private:
  int fd_ = -1;
  CanStatus status_{};
  std::uint32_t kernel_drops_ = 0;  // last SO_RXQ_OVFL value
  std::uint64_t tx_ = 0, rx_ = 0, tx_busy_ = 0;
  int last_errno_ = 0;
  std::string error_;
  CanLinkInfo link_{};
};
static_assert(CanPort<SocketCanPort>);

}  // namespace bf::hal
