// The firmware's RSI path (firmware/rsi RsiLink + correction limiter) packaged as the sensor side
// for the robot emulator: in-process over hal/virtual's datagram net (lockstep, deterministic) or
// over a real UDP socket in a thread (what the latency benchmark and loopback tests drive when no
// beltforced is running). The correction each cycle is a constant request passed through the
// limiter, so tests can see the robot integrate it and the limiter stop it at POSCORR.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

#include "firmware/rsi/correction_limiter.hpp"
#include "firmware/rsi/rsi_link.hpp"
#include "hal/datagram.hpp"

namespace bf::emu {

struct ResponderConfig {
  rsi::LinkConfig link{};          // robot address filled in by the user of the responder
  rsi::LimiterConfig limits{};
  Pose6 request{};                 // requested increment per cycle (mm, deg), before limiting
  std::uint64_t stop_after = 0;    // send <Stop>1</Stop> in this many-th reply (0: never)
  int rt_priority = 0;             // UDP responder thread: SCHED_FIFO priority (0: leave the scheduler alone)
};

struct ResponderStats {
  rsi::LinkCounters link{};
  std::uint64_t total_clipped = 0;  // replies whose increment the POSCORR envelope cut
};

// Lockstep: answer(packet) returns the reply the firmware path sends, or nullopt.
class VirtualRsiResponder {
 public:
  explicit VirtualRsiResponder(ResponderConfig cfg);
  ~VirtualRsiResponder();
  std::optional<std::string> answer(std::string_view packet);
  // The same packet sent from another address (192.168.1.99): the link must not answer it.
  std::optional<std::string> answer_from_stranger(std::string_view packet);
  ResponderStats stats() const;
  static constexpr hal::Endpoint kRobot{0xC0A80114, 49152};   // 192.168.1.20
  static constexpr hal::Endpoint kSensor{0xC0A8010A, 49152};  // 192.168.1.10

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A thread serving RSI over UDP at `bind` until stop(). The robot address in cfg.link decides who
// is answered.
class UdpRsiResponder {
 public:
  UdpRsiResponder(ResponderConfig cfg, hal::Endpoint bind);
  ~UdpRsiResponder();
  hal::Endpoint local() const { return local_; }
  void stop();
  ResponderStats stats() const;  // valid after stop()

 private:
  void run();
  ResponderConfig cfg_;
  hal::Endpoint local_{};
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  ResponderStats stats_{};
  std::thread thread_;
  struct Link;
  std::unique_ptr<Link> link_;
};

// Bare UDP echo for comparison: answers every datagram with a reply of `reply_size` bytes whose
// last 40 bytes are the request's last 40 (where the IPOC is), without parsing.
class UdpEcho {
 public:
  UdpEcho(hal::Endpoint bind, std::size_t reply_size, int rt_priority = 0);
  ~UdpEcho();
  hal::Endpoint local() const { return local_; }
  void stop();
  std::uint64_t answered() const { return answered_.load(); }

 private:
  struct Link;
  std::unique_ptr<Link> link_;
  hal::Endpoint local_{};
  std::size_t reply_size_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> answered_{0};
  std::thread thread_;
};

}  // namespace bf::emu
