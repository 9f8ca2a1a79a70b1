// CRC-32 (IEEE 802.3 / zlib: reflected polynomial 0xEDB88320, init and final XOR 0xFFFFFFFF;
// check value of "123456789" is 0xCBF43926). Nibble table: 64 bytes of flash, two lookups a byte.
#pragma once

#include <array>
#include <cstdint>
#include <span>

namespace bf::params {

namespace detail {
constexpr std::array<std::uint32_t, 16> make_crc_nibbles() {
  std::array<std::uint32_t, 16> t{};
  for (std::uint32_t n = 0; n < 16; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 4; ++k) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
    t[n] = c;
  }
  return t;
}
inline constexpr auto kCrcNibbles = make_crc_nibbles();
}  // namespace detail

// Continues a running CRC: crc32(b, crc32(a)) == crc32(a ++ b).
constexpr std::uint32_t crc32(std::span<const std::uint8_t> data, std::uint32_t crc = 0) {
  crc = ~crc;
  for (std::uint8_t b : data) {
    crc ^= b;
    crc = (crc >> 4) ^ detail::kCrcNibbles[crc & 0x0Fu];
    crc = (crc >> 4) ^ detail::kCrcNibbles[crc & 0x0Fu];
  }
  return ~crc;
}

}  // namespace bf::params
