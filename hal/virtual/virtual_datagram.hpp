// In-process datagram network (stands in for UDP): ports bound to distinct Endpoints; send_to()
// puts a datagram in the queue of the port bound at `to` with the sender's endpoint as `from`.
// Datagrams to an endpoint nobody has bound are lost silently, as with UDP (counted).
// Fixed capacity, no heap: kMaxPorts * kQueue * kMaxPayload bytes (~70 KB) - give the net static
// storage in tests rather than a small stack.
//
// Fault injection (deterministic): drop every Nth datagram; with set_clock(), delay every
// datagram (and every Nth one by an extra amount) until the VirtualClock passes its release time;
// inject() sends from any endpoint (a foreign peer) without binding it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/datagram.hpp"
#include "hal/virtual/virtual_clock.hpp"

namespace bf::hal {

class VirtualDatagramNet;

class VirtualDatagramPort {
 public:
  std::int32_t receive(std::span<std::uint8_t> buf, Endpoint& from);
  IoResult send_to(std::span<const std::uint8_t> buf, const Endpoint& to);

  Endpoint local() const { return local_; }
  std::size_t pending() const;
  std::uint32_t overflows() const { return overflows_; }  // datagrams lost to a full queue

  static constexpr std::size_t kQueue = 8;
  static constexpr std::size_t kMaxPayload = 1472;  // UDP payload in one 1500-byte Ethernet frame

 private:
  friend class VirtualDatagramNet;
  struct Datagram {
    Endpoint from;
    std::uint16_t len;
    std::array<std::uint8_t, kMaxPayload> bytes;
  };
  void deliver(const Endpoint& from, std::span<const std::uint8_t> buf);

  VirtualDatagramNet* net_ = nullptr;
  Endpoint local_{};
  std::array<Datagram, kQueue> queue_{};
  std::size_t head_ = 0, count_ = 0;
  std::uint32_t overflows_ = 0;
};
static_assert(DatagramPort<VirtualDatagramPort>);

class VirtualDatagramNet {
 public:
  static constexpr std::size_t kMaxPorts = 6;
  static constexpr std::size_t kMaxInFlight = 16;

  // Binds a port at `at`; nullptr when the endpoint is taken or the net is full.
  VirtualDatagramPort* bind(const Endpoint& at);

  // Sends one datagram as if from `from` (a peer that need not be bound).
  IoResult inject(const Endpoint& from, std::span<const std::uint8_t> buf, const Endpoint& to);

  void drop_every(std::uint32_t n) { drop_every_ = n; }
  void set_clock(const VirtualClock* clock) { clock_ = clock; }
  void set_delay_ns(std::uint64_t d) { delay_ns_ = d; }
  void delay_every(std::uint32_t n, std::uint64_t extra_ns) { late_every_ = n; late_extra_ns_ = extra_ns; }
  void deliver_due();

  std::uint32_t sent() const { return sent_; }
  std::uint32_t dropped() const { return dropped_; }        // by drop_every or a full in-flight queue
  std::uint32_t unroutable() const { return unroutable_; }  // no port bound at the destination
  std::size_t in_flight() const { return n_flight_; }

 private:
  struct InFlight {
    std::uint64_t release_ns;
    Endpoint from, to;
    std::uint16_t len;
    std::array<std::uint8_t, VirtualDatagramPort::kMaxPayload> bytes;
  };
  void route(const Endpoint& from, const Endpoint& to, std::span<const std::uint8_t> buf);

  std::array<VirtualDatagramPort, kMaxPorts> ports_{};
  std::size_t n_ports_ = 0;
  std::uint32_t drop_every_ = 0, sent_ = 0, dropped_ = 0, unroutable_ = 0, late_every_ = 0;
  const VirtualClock* clock_ = nullptr;
  std::uint64_t delay_ns_ = 0, late_extra_ns_ = 0, last_release_ns_ = 0;
  std::array<InFlight, kMaxInFlight> flight_{};
  std::size_t flight_head_ = 0, n_flight_ = 0;
};

}  // namespace bf::hal
