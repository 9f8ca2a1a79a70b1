// libFuzzer: the CAN tunnel datagram decoder (firmware/net/can_tunnel.hpp), what the emulated
// board and the host bridge read from UDP. Invariants: a datagram is either refused whole or its
// frames re-encode to exactly the same bytes (the format has one spelling per content).
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "firmware/net/can_tunnel.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace bf::net::cantunnel;
  Header h;
  std::array<bf::hal::CanFrame, kMaxFrames> frames{};
  if (decode(std::span<const std::uint8_t>(data, size), h, frames) != Malformed::None) return 0;
  std::array<std::uint8_t, kMaxDatagram> again{};
  const std::size_t n = encode(h, std::span<const bf::hal::CanFrame>(frames.data(), h.count), again);
  if (n != size || std::memcmp(again.data(), data, size) != 0) __builtin_trap();
  return 0;
}
