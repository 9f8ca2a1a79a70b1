// STM32H743 Ethernet MAC (Synopsys DWC Ethernet QoS, RM0433 §58) in RMII mode with the
// NUCLEO-H743ZI2's LAN8742A PHY (address 0), polled, satisfying net::EthernetMac. The stack on
// top is firmware/net (ARP/IPv4/UDP). Descriptors and frame buffers live in section .eth_dma (D2
// SRAM3, linker/mem_stm32h743.ld), which the board maps non-cacheable (MPU region 0), so no
// cache maintenance is needed around the DMA.
//   init(mac)      RMII select, clocks, DMA reset, rings, MAC address, PHY auto-negotiation
//                  (waits up to ~3 s for a link; false if none: the caller retries via poll_link)
//   receive(buf)   the next good frame (CRC stripped) or 0; frames with a DMA error summary are
//                  dropped and counted
//   send(frame)    WouldBlock when the next TX descriptor is still owned by the DMA
// Not run on hardware yet (no board in CI): written against RM0433 Rev 8 and the LAN8742A data
// sheet, reviewed, compiled with -Werror.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "hal/can.hpp"  // IoResult

namespace bf::stm32h7 {

struct EthCounters {
  std::uint32_t rx_frames = 0, rx_errors = 0, rx_too_big = 0, tx_frames = 0, tx_busy = 0;
};

class EthMac {
 public:
  static constexpr std::size_t kRxDesc = 4, kTxDesc = 2, kBufBytes = 1536;

  bool init(const std::array<std::uint8_t, 6>& mac);
  // Re-reads the PHY: true when the link is up (and sets the MAC's speed/duplex to match).
  bool poll_link();
  std::int32_t receive(std::span<std::uint8_t> buf);
  hal::IoResult send(std::span<const std::uint8_t> frame);
  const EthCounters& counters() const { return n_; }

 private:
  std::uint32_t rx_next_ = 0, tx_next_ = 0;
  EthCounters n_{};
  bool link_ = false;
};

}  // namespace bf::stm32h7
