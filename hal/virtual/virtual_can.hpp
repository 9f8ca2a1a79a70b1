// In-process CAN bus: several nodes attached to one VirtualCanBus; a frame sent by one node is
// delivered to every other node whose acceptance filters pass it (as on a real bus, the sender
// does not receive its own frame). Fixed capacity, no heap: usable from firmware tests.
//
// Fault injection (deterministic): drop every Nth frame, corrupt (flip a data bit of) every Nth
// frame, force a node bus-off. Delivery is immediate; timing is the caller's virtual clock.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/can.hpp"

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
  std::size_t pending() const { return count_; }

 private:
  friend class VirtualCanBus;
  static constexpr std::size_t kQueue = 256;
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
  // Attaches a new node; returns nullptr when the bus is full.
  VirtualCanPort* attach();

  // Fault injection: 0 disables. Counted over all frames sent on the bus.
  void drop_every(std::uint32_t n) { drop_every_ = n; }
  void corrupt_every(std::uint32_t n) { corrupt_every_ = n; }
  std::uint32_t frames_sent() const { return sent_; }
  std::uint32_t frames_dropped() const { return dropped_; }

  // Optional tap that sees every frame put on the bus (like candump); called before delivery.
  using Tap = void (*)(void* ctx, const CanFrame& f);
  void set_tap(Tap tap, void* ctx) { tap_ = tap; tap_ctx_ = ctx; }

 private:
  friend class VirtualCanPort;
  void broadcast(const VirtualCanPort* from, const CanFrame& f);

  std::array<VirtualCanPort, kMaxNodes> nodes_{};
  std::size_t n_nodes_ = 0;
  std::uint32_t drop_every_ = 0, corrupt_every_ = 0, sent_ = 0, dropped_ = 0;
  Tap tap_ = nullptr;
  void* tap_ctx_ = nullptr;
};

}  // namespace bf::hal
