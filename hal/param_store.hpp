// Parameter store contract: one opaque record (the serialized parameter set, framed and CRC'd by
// firmware/params), saved atomically.
//   load(buf)   copy the newest complete record into buf; returns its length, 0 when the store is
//               empty, -1 when what is stored is unreadable or larger than buf.
//   save(rec)   store rec so that a power cut at any point leaves either the old or the new record
//               loadable, never a mix (Linux: write + fsync + rename; MCU: two flash sectors).
#pragma once

#include <concepts>
#include <cstdint>
#include <span>

#include "hal/can.hpp"  // IoResult

namespace bf::hal {

template <class T>
concept ParamStore = requires(T& s, std::span<std::uint8_t> out, std::span<const std::uint8_t> rec) {
  { s.load(out) } -> std::same_as<std::int32_t>;
  { s.save(rec) } -> std::same_as<IoResult>;
};

}  // namespace bf::hal
