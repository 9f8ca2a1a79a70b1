// In-process CAN bus: several nodes attached to one VirtualCanBus; a frame sent by one node is
// delivered to every other node whose acceptance filters pass it (as on a real bus, the sender
// does not receive its own frame). Fixed capacity, no heap: usable from firmware tests.
//
// Fault injection (deterministic): drop every Nth frame, corrupt (flip a data bit of) every Nth
// frame, force a node bus-off, inject error-frame states (warning/passive) and an RX overflow.
// Delivery is immediate unless a delay is set: with set_clock() + set_delay_ns() (and optionally
// delay_every() for an extra late frame) frames wait in a bus-side queue and reach the receivers
// once the VirtualClock has passed their release time (checked on every receive()/pending()).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/can.hpp"
#include "hal/virtual/virtual_clock.hpp"

namespace bf::hal {

class VirtualCanBus;

class VirtualCanPort {
 public:
  IoResult send(const CanFrame& f);
  IoResult receive(CanFrame& f);
  IoResult set_filters(std::span<const CanFilter> filters);
  CanStatus status() const { return status_; }

  // Test hooks.
  void force_bus_off(bool off);
  // Sets the error state and counters as a controller's error frame would (state is recomputed
  // from the counters with the ISO 11898-1 thresholds: 96 warning, 128 passive, 256 bus-off).
  void inject_error_counters(std::uint16_t tec, std::uint16_t rec);
  std::size_t pending() const;
  static constexpr std::size_t kQueue = 256;

 private:
  friend class VirtualCanBus;
  static constexpr std::size_t kMaxFilters = 16;
  void deliver(const CanFrame& f);

  VirtualCanBus* bus_ = nullptr;
  std::array<CanFrame, kQueue> queue_{};
  std::size_t head_ = 0, count_ = 0;
  std::array<CanFilter, kMaxFilters> filters_{};
  std::size_t n_filters_ = 0;
  CanStatus status_{};
};
static_assert(CanPort<VirtualCanPort>);

class VirtualCanBus {
 public:
  static constexpr std::size_t kMaxNodes = 8;
  static constexpr std::size_t kMaxInFlight = 256;
  // Attaches a new node; returns nullptr when the bus is full.
  VirtualCanPort* attach();

  // Fault injection: 0 disables. Counted over all frames sent on the bus.
  void drop_every(std::uint32_t n) { drop_every_ = n; }
  void corrupt_every(std::uint32_t n) { corrupt_every_ = n; }
  std::uint32_t frames_sent() const { return sent_; }
  std::uint32_t frames_dropped() const { return dropped_; }

  // Delay injection. Without a clock, delays are ignored (immediate delivery). Every frame waits
  // delay_ns; every Nth frame waits extra_ns more (a late frame). Frames keep bus order: a late
  // frame holds back the ones sent after it, like a busy bus. When kMaxInFlight frames are
  // waiting, a new frame is dropped and counted in frames_dropped().
  void set_clock(const VirtualClock* clock) { clock_ = clock; }
  void set_delay_ns(std::uint64_t delay_ns) { delay_ns_ = delay_ns; }
  void delay_every(std::uint32_t n, std::uint64_t extra_ns) { late_every_ = n; late_extra_ns_ = extra_ns; }
  std::size_t in_flight() const { return n_flight_; }
  // Delivers every frame whose release time has passed (receive() calls this itself).
  void deliver_due();

  // Optional tap that sees every frame put on the bus (like candump); called before delivery.
  using Tap = void (*)(void* ctx, const CanFrame& f);
  void set_tap(Tap tap, void* ctx) { tap_ = tap; tap_ctx_ = ctx; }

 private:
  friend class VirtualCanPort;
  struct InFlight {
    std::uint64_t release_ns;
    const VirtualCanPort* from;
    CanFrame frame;
  };
  void broadcast(const VirtualCanPort* from, const CanFrame& f);
  void fan_out(const VirtualCanPort* from, const CanFrame& f);

  std::array<VirtualCanPort, kMaxNodes> nodes_{};
  std::size_t n_nodes_ = 0;
  std::uint32_t drop_every_ = 0, corrupt_every_ = 0, sent_ = 0, dropped_ = 0;
  Tap tap_ = nullptr;
  void* tap_ctx_ = nullptr;

  const VirtualClock* clock_ = nullptr;
  std::uint64_t delay_ns_ = 0, late_extra_ns_ = 0, last_release_ns_ = 0;
  std::uint32_t late_every_ = 0;
  std::array<InFlight, kMaxInFlight> flight_{};
  std::size_t flight_head_ = 0, n_flight_ = 0;
};

}  // namespace bf::hal
