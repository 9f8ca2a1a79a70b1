// CAN port contract. Every implementation (hal/virtual, hal/linux SocketCAN, hal/stm32h7 FDCAN)
// satisfies bf::hal::CanPort with the same semantics, so firmware code is written once against
// the concept and checked at compile time (no virtual calls on the hot path).
//
// Semantics:
//   send(frame)      queue one classic CAN frame; WouldBlock when the TX queue is full. Never blocks.
//   receive(frame)   pop the oldest received frame that passed the acceptance filters; WouldBlock
//                    when none. Never blocks.
//   set_filters(f)   replace the acceptance filters: a frame is accepted when (id & mask) == (f.id & mask)
//                    for any filter; an empty list accepts everything.
//   status()         bus state and error counters (bus-off is reported, never hidden).
#pragma once

#include <array>
#include <concepts>
#include <cstdint>
#include <span>

namespace bf::hal {

// [[nodiscard]]: every call that returns one says whether the I/O happened; ignoring it is a bug
// unless the caller says why with a (void) cast and a comment.
enum class [[nodiscard]] IoResult : std::uint8_t { Ok, WouldBlock, Error };

struct CanFrame {
  std::uint32_t id = 0;  // 11-bit (or 29-bit when extended)
  std::uint8_t dlc = 0;  // 0..8
  bool extended = false;
  bool rtr = false;
  std::array<std::uint8_t, 8> data{};
};

struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
};

enum class CanBusState : std::uint8_t { ErrorActive, ErrorWarning, ErrorPassive, BusOff };

struct CanStatus {
  CanBusState state = CanBusState::ErrorActive;
  std::uint16_t tx_errors = 0;  // transmit error counter (TEC)
  std::uint16_t rx_errors = 0;  // receive error counter (REC)
  std::uint32_t rx_overflows = 0;
  std::uint32_t error_frames = 0;
  std::uint32_t bus_off_count = 0;
};

constexpr bool can_filter_accepts(std::span<const CanFilter> filters, const CanFrame& f) {
  if (filters.empty()) return true;
  for (const auto& flt : filters)
    if ((f.id & flt.mask) == (flt.id & flt.mask)) return true;
  return false;
}

template <class T>
concept CanPort = requires(T& port, const CanFrame& tx, CanFrame& rx, std::span<const CanFilter> filters) {
  { port.send(tx) } -> std::same_as<IoResult>;
  { port.receive(rx) } -> std::same_as<IoResult>;
  { port.set_filters(filters) } -> std::same_as<IoResult>;
  { port.status() } -> std::same_as<CanStatus>;
};

}  // namespace bf::hal
