// SMSC LAN9118 Ethernet controller as QEMU emulates it on mps2-an500 (base 0xA0000000,
// `-nic user,model=lan9118`), polled, satisfying net::EthernetMac: the emulated board's stand-in
// for the STM32H7's MAC, so the same ARP/IPv4/UDP stack and RSI link run on the target ISA.
// Register offsets and bits: SMSC LAN9118 data sheet rev. 1.5, §5 (system CSRs) and §6 (MAC CSRs,
// reached indirectly through MAC_CSR_CMD/MAC_CSR_DATA).
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "hal/can.hpp"  // IoResult

namespace bf::mps2 {

class Lan9118 {
 public:
  static constexpr std::uint32_t kBase = 0xA0000000;

  // Soft reset, MAC address (all zero: keep the one the emulator was given), RX/TX on.
  // false when the chip does not answer (BYTE_TEST) or the reset does not finish.
  bool init(std::array<std::uint8_t, 6>& mac);
  std::int32_t receive(std::span<std::uint8_t> buf);
  hal::IoResult send(std::span<const std::uint8_t> frame);

  std::uint32_t rx_errors = 0, rx_too_big = 0;
};

}  // namespace bf::mps2
