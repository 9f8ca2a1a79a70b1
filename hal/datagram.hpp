// Datagram link contract (UDP for KUKA RSI). Implementations: hal/virtual (in-process),
// hal/linux (UDP socket), the MCU's own IPv4/UDP stack.
//
// Semantics:
//   receive(buf, from)  copy the next datagram into buf and return its length; kNoDatagram (0)
//                       when none is waiting; kDatagramError (-1) on error or when the datagram did
//                       not fit in buf (it is dropped, never half-used); kEmptyDatagram (-2) when a
//                       datagram with no payload arrived (consumed: the caller counts it, since a
//                       zero-length datagram is input, not silence). `from` is the sender. Never
//                       blocks.
//   send_to(buf, to)    send one datagram; never blocks.
// The allowed-peer check is the caller's (firmware/rsi): the link reports every sender.
#pragma once

#include <concepts>
#include <cstdint>
#include <span>

#include "hal/can.hpp"  // IoResult

namespace bf::hal {

struct Endpoint {
  std::uint32_t ipv4 = 0;  // host byte order, e.g. 0x7F000001 for 127.0.0.1
  std::uint16_t port = 0;
  friend constexpr bool operator==(const Endpoint&, const Endpoint&) = default;
};

inline constexpr std::int32_t kNoDatagram = 0;
inline constexpr std::int32_t kDatagramError = -1;
inline constexpr std::int32_t kEmptyDatagram = -2;

template <class T>
concept DatagramPort = requires(T& link, std::span<std::uint8_t> rx, std::span<const std::uint8_t> tx, Endpoint& from,
                                const Endpoint& to) {
  { link.receive(rx, from) } -> std::same_as<std::int32_t>;
  { link.send_to(tx, to) } -> std::same_as<IoResult>;
};

}  // namespace bf::hal
