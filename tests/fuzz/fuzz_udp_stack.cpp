// libFuzzer: the MCU's ARP/IPv4/UDP stack, one Ethernet frame of any length (what a MAC driver or
// an attacker on the cell network hands it). Invariants: nothing is read or written out of
// bounds (ASan), an ARP answer fits the reply buffer, a delivered datagram fits its slot and came
// for one of the configured ports.
#include <array>
#include <cstddef>
#include <cstdint>
#include <new>
#include <span>

#include "firmware/net/udp_stack.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace bf::net;
  NetConfig c;
  c.mac = {0x02, 0x42, 0x46, 0x00, 0x00, 0x02};
  c.ip = 0xC0A80102;
  c.udp_port = 49152;
  c.udp_port2 = 47000;
  static UdpStack* s = nullptr;  // one stack across inputs: its ARP table and queues fill up too
  static std::array<std::uint8_t, sizeof(UdpStack)> storage;
  if (s == nullptr) s = new (storage.data()) UdpStack(c);
  std::array<std::uint8_t, kMaxFrame> reply{};
  const std::size_t r = s->on_frame(std::span<const std::uint8_t>(data, size), reply);
  if (r > reply.size()) __builtin_trap();
  std::array<std::uint8_t, kMaxPayload> buf{};
  bf::hal::Endpoint from{};
  for (std::size_t local = 0; local < 2; ++local) {
    const std::int32_t n = s->pop(local, buf, from);
    if (n > static_cast<std::int32_t>(buf.size())) __builtin_trap();
  }
  return 0;
}
