// FDCAN (Bosch M_CAN as integrated in the STM32H7, RM0433 §56) in classic CAN mode: the pure
// part of the driver, host-testable: nominal bit timing, message RAM layout, and the encoding of
// standard-ID filter, RX FIFO and TX buffer elements (RM0433 §56.4.18-§56.4.21).
#pragma once

#include <cstdint>
#include <span>

#include "hal/can.hpp"

namespace bf::stm32h7::fdcan {

// FDCAN1 registers and the message RAM (RM0433 §2.3.2, §56.4.1).
inline constexpr std::uintptr_t kRegs1 = 0x4000A000, kRam1 = 0x4000AC00;

// --- nominal bit timing (NBTP): bit = (1 + tseg1 + tseg2) time quanta of brp kernel clocks ----
struct BitTiming {
  std::uint32_t brp = 0, tseg1 = 0, tseg2 = 0, sjw = 0;  // actual values (register holds value - 1)
};

// Bit timing for bitrate_hz from kernel_hz with the sample point nearest sample_permille (CiA 301:
// 875 up to 800 kbit/s, 750 at 1 Mbit/s), using the smallest prescaler that gives 8..80 quanta
// (more quanta: finer sample point and resynchronisation). SJW = tseg2 (maximum tolerance to
// oscillator error). Returns brp = 0 when no exact division exists.
constexpr BitTiming bit_timing(std::uint32_t kernel_hz, std::uint32_t bitrate_hz, std::uint32_t sample_permille) {
  for (std::uint32_t brp = 1; brp <= 512; ++brp) {
    if (kernel_hz % (brp * bitrate_hz) != 0) continue;
    const std::uint32_t tq = kernel_hz / (brp * bitrate_hz);
    if (tq < 8 || tq > 80) continue;
    // sample point after (1 + tseg1) quanta
    const std::uint32_t before = (tq * sample_permille + 500) / 1000;  // 1 + tseg1
    if (before < 2 || before >= tq) continue;
    BitTiming t{brp, before - 1, tq - before, 0};
    if (t.tseg1 > 256 || t.tseg2 > 128 || t.tseg2 < 1) continue;
    t.sjw = t.tseg2;
    return t;
  }
  return {};
}

// NBTP register value: NSJW[31:25], NBRP[24:16], NTSEG1[15:8], NTSEG2[6:0], each value - 1.
constexpr std::uint32_t nbtp(const BitTiming& t) {
  return ((t.sjw - 1) << 25) | ((t.brp - 1) << 16) | ((t.tseg1 - 1) << 8) | (t.tseg2 - 1);
}

// --- message RAM layout (word offsets from the message RAM start, FDCAN1's share) -----------
struct Layout {
  std::uint32_t std_filter_words = 0, std_filters = 0;  // 1 word per standard filter element
  std::uint32_t rx0_words = 0, rx0_elements = 0;        // 2 header + 2 data words (8-byte data)
  std::uint32_t tx_words = 0, tx_elements = 0;          // same element size
};
inline constexpr std::uint32_t kElementWords = 4;
inline constexpr std::uint32_t kMaxFilters = 16;

constexpr Layout default_layout() {
  Layout l;
  l.std_filter_words = 0;
  l.std_filters = kMaxFilters;
  l.rx0_words = l.std_filter_words + l.std_filters;
  l.rx0_elements = 32;  // 32 frames = 3.6 ms of a saturated 1 Mbit/s bus
  l.tx_words = l.rx0_words + l.rx0_elements * kElementWords;
  l.tx_elements = 16;
  return l;
}
constexpr std::uint32_t layout_words(const Layout& l) { return l.tx_words + l.tx_elements * kElementWords; }

// SIDFC: LSS[23:16] number of filters, FLSSA[15:2] start (byte offset, word aligned).
constexpr std::uint32_t sidfc(const Layout& l, std::uint32_t n_filters) { return (n_filters << 16) | (l.std_filter_words * 4); }
// RXF0C: F0OM[31] = 0 (blocking: a full FIFO drops the newest and flags RF0L), F0S[22:16], F0SA[15:2].
constexpr std::uint32_t rxf0c(const Layout& l) { return (l.rx0_elements << 16) | (l.rx0_words * 4); }
// TXBC: TFQM[30] = 0 (FIFO order), TFQS[29:24] FIFO elements, NDTB = 0 dedicated buffers, TBSA[15:2].
constexpr std::uint32_t txbc(const Layout& l) { return (l.tx_elements << 24) | (l.tx_words * 4); }

// --- elements -------------------------------------------------------------------------------
// Standard filter: SFT[31:30] = 2 (classic: SFID1 = id, SFID2 = mask), SFEC[29:27] = 1 (to FIFO0).
constexpr std::uint32_t std_filter(const hal::CanFilter& f) {
  return (2u << 30) | (1u << 27) | ((f.id & 0x7FFu) << 16) | (f.mask & 0x7FFu);
}
// With no filter configured: every standard frame goes to FIFO0 (GFC.ANFS = 0), matching
// hal::can_filter_accepts's "empty list accepts everything". With filters: non-matching
// standard frames are rejected (ANFS = 2). Extended and remote frames are always rejected
// (ANFE = 2, RRFS = RRFE = 1): the cell's CAN traffic is 11-bit only.
constexpr std::uint32_t gfc(std::uint32_t n_filters) {
  return ((n_filters == 0 ? 0u : 2u) << 4) | (2u << 2) | (1u << 1) | 1u;
}

// TX element T0: XTD[30], RTR[29], ID[28:0] (an 11-bit ID sits in [28:18]); T1: DLC[19:16],
// FDF = BRS = 0 (classic), EFC = 0 (no event FIFO), MM = 0. T2/T3: data bytes 0..3 / 4..7, LSB first.
struct Element {
  std::uint32_t w[kElementWords]{};
};
constexpr Element tx_element(const hal::CanFrame& f) {
  Element e;
  e.w[0] = (f.extended ? (1u << 30) | (f.id & 0x1FFFFFFFu) : (f.id & 0x7FFu) << 18) | (f.rtr ? 1u << 29 : 0u);
  e.w[1] = static_cast<std::uint32_t>(f.dlc & 0xFu) << 16;
  for (std::uint32_t i = 0; i < 8; ++i) e.w[2 + i / 4] |= static_cast<std::uint32_t>(f.data[i]) << (8 * (i % 4));
  return e;
}
// RX element R0: ESI[31], XTD[30], RTR[29], ID; R1: ANMF[31], FIDX[30:24], FDF[21], BRS[20],
// DLC[19:16], RXTS[15:0]. A classic DLC above 8 means 8 data bytes (ISO 11898-1).
constexpr hal::CanFrame rx_frame(const Element& e) {
  hal::CanFrame f;
  f.extended = (e.w[0] & (1u << 30)) != 0;
  f.rtr = (e.w[0] & (1u << 29)) != 0;
  f.id = f.extended ? (e.w[0] & 0x1FFFFFFFu) : ((e.w[0] >> 18) & 0x7FFu);
  f.dlc = static_cast<std::uint8_t>((e.w[1] >> 16) & 0xFu);
  const std::uint32_t n = f.dlc > 8 ? 8 : f.dlc;
  for (std::uint32_t i = 0; i < n; ++i) f.data[i] = static_cast<std::uint8_t>(e.w[2 + i / 4] >> (8 * (i % 4)));
  return f;
}

// ECR/PSR -> hal::CanStatus fields (counters are the driver's).
constexpr hal::CanBusState bus_state(std::uint32_t psr) {
  if ((psr & (1u << 7)) != 0) return hal::CanBusState::BusOff;
  if ((psr & (1u << 5)) != 0) return hal::CanBusState::ErrorPassive;
  if ((psr & (1u << 6)) != 0) return hal::CanBusState::ErrorWarning;
  return hal::CanBusState::ErrorActive;
}
constexpr std::uint16_t tec(std::uint32_t ecr) { return static_cast<std::uint16_t>(ecr & 0xFFu); }
constexpr std::uint16_t rec(std::uint32_t ecr) { return static_cast<std::uint16_t>((ecr >> 8) & 0x7Fu); }
constexpr std::uint32_t cel(std::uint32_t ecr) { return (ecr >> 16) & 0xFFu; }

}  // namespace bf::stm32h7::fdcan
