#include "hal/stm32h7/eth_mac.hpp"

#include "hal/stm32h7/regs.hpp"

namespace bf::stm32h7 {
namespace {

// RM0433 §58.11 register map (base 0x4002_8000).
constexpr std::uint32_t kEth = 0x40028000;
constexpr std::uint32_t MACCR = 0x0000, MACPFR = 0x0008, MACMDIOAR = 0x0200, MACMDIODR = 0x0204, MACA0HR = 0x0300,
                        MACA0LR = 0x0304, MTLTXQOMR = 0x0D00, MTLRXQOMR = 0x0D30, DMAMR = 0x1000, DMASBMR = 0x1004,
                        DMACCR = 0x1100, DMACTXCR = 0x1104, DMACRXCR = 0x1108, DMACTXDLAR = 0x1114,
                        DMACRXDLAR = 0x111C, DMACTXDTPR = 0x1120, DMACRXDTPR = 0x1128, DMACTXRLR = 0x112C,
                        DMACRXRLR = 0x1130, DMACSR = 0x1160;
// MACCR: RE, TE, DM (full duplex), FES (100 Mbit/s), ACS + CST (strip pad/CRC)
constexpr std::uint32_t MACCR_RE = 1u << 0, MACCR_TE = 1u << 1, MACCR_DM = 1u << 13, MACCR_FES = 1u << 14,
                        MACCR_ACS = 1u << 20, MACCR_CST = 1u << 21;
// Descriptor bits (normal descriptors, §58.10.3/4)
constexpr std::uint32_t DES3_OWN = 1u << 31, TDES3_FD = 1u << 29, TDES3_LD = 1u << 28, RDES3_IOC = 1u << 30,
                        RDES3_BUF1V = 1u << 24, RDES3_ES = 1u << 15, RDES3_FD = 1u << 29, RDES3_LD = 1u << 28,
                        RDES3_CTXT = 1u << 30;

// LAN8742A (IEEE 802.3 clause 22 registers + its special control/status register 31).
constexpr std::uint32_t kPhy = 0, kBmcr = 0, kBmsr = 1, kPscsr = 31;
constexpr std::uint32_t BMCR_RESET = 1u << 15, BMCR_ANEN = 1u << 12, BMCR_ANRESTART = 1u << 9;
constexpr std::uint32_t BMSR_LINK = 1u << 2, BMSR_ANDONE = 1u << 5;

struct Desc {
  volatile std::uint32_t d[4];
};

// Non-cacheable D2 SRAM3 (MPU region 0): the DMA and the CPU see the same bytes.
__attribute__((section(".eth_dma"), aligned(32))) Desc g_rx_desc[EthMac::kRxDesc];
__attribute__((section(".eth_dma"), aligned(32))) Desc g_tx_desc[EthMac::kTxDesc];
__attribute__((section(".eth_dma"), aligned(32))) std::uint8_t g_rx_buf[EthMac::kRxDesc][EthMac::kBufBytes];
__attribute__((section(".eth_dma"), aligned(32))) std::uint8_t g_tx_buf[EthMac::kTxDesc][EthMac::kBufBytes];

volatile std::uint32_t& e(std::uint32_t off) { return reg(kEth + off); }
std::uint32_t addr(const volatile void* p) { return reinterpret_cast<std::uint32_t>(p); }

// MDIO clause 22 access, CR = 4: HCLK 150-250 MHz / 102 (2.35 MHz MDC at 240 MHz).
bool mdio_wait() {
  for (std::uint32_t i = 0; i < 1'000'000; ++i)
    if ((e(MACMDIOAR) & 1u) == 0) return true;
  return false;
}
bool mdio_write(std::uint32_t r, std::uint32_t v) {
  if (!mdio_wait()) return false;
  e(MACMDIODR) = v & 0xFFFFu;
  e(MACMDIOAR) = (kPhy << 21) | (r << 16) | (4u << 8) | (1u << 2) | 1u;  // GOC = 01 write, GB
  return mdio_wait();
}
bool mdio_read(std::uint32_t r, std::uint32_t& v) {
  if (!mdio_wait()) return false;
  e(MACMDIOAR) = (kPhy << 21) | (r << 16) | (4u << 8) | (3u << 2) | 1u;  // GOC = 11 read, GB
  if (!mdio_wait()) return false;
  v = e(MACMDIODR) & 0xFFFFu;
  return true;
}

void rx_give(std::uint32_t i) {
  g_rx_desc[i].d[0] = addr(g_rx_buf[i]);
  g_rx_desc[i].d[1] = 0;
  g_rx_desc[i].d[2] = 0;
  asm volatile("dmb" ::: "memory");
  g_rx_desc[i].d[3] = DES3_OWN | RDES3_IOC | RDES3_BUF1V;
}

void pins_rmii() {
  // NUCLEO-H743ZI2 RMII, all AF11: PA1 REF_CLK, PA2 MDIO, PA7 CRS_DV, PC1 MDC, PC4 RXD0,
  // PC5 RXD1, PG11 TX_EN, PG13 TXD0, PB13 TXD1 (UM2407 Table 16 / solder bridges as shipped).
  reg(rcc::AHB4ENR) = reg(rcc::AHB4ENR) | (rcc::ahb4enr_gpio('A') | rcc::ahb4enr_gpio('B') | rcc::ahb4enr_gpio('C') | rcc::ahb4enr_gpio('G'));
  read_back(rcc::AHB4ENR);
  struct Pin {
    char port;
    std::uint32_t n;
  };
  constexpr Pin pins[] = {{'A', 1}, {'A', 2}, {'A', 7}, {'C', 1}, {'C', 4}, {'C', 5}, {'G', 11}, {'G', 13}, {'B', 13}};
  for (const Pin& p : pins) {
    const std::uint32_t b = gpio::base(p.port);
    reg(b + gpio::MODER) = (reg(b + gpio::MODER) & ~(3u << (2 * p.n))) | (2u << (2 * p.n));        // AF
    reg(b + gpio::OSPEEDR) = reg(b + gpio::OSPEEDR) | (3u << (2 * p.n));                            // very high
    const std::uint32_t afr = p.n < 8 ? gpio::AFRL : gpio::AFRH;
    const std::uint32_t sh = 4 * (p.n % 8);
    reg(b + afr) = (reg(b + afr) & ~(0xFu << sh)) | (11u << sh);
  }
}

}  // namespace

bool EthMac::init(const std::array<std::uint8_t, 6>& mac) {
  // RMII must be selected while the MAC is held in reset / before its clocks run (§58.4.2).
  reg(rcc::APB4ENR) = reg(rcc::APB4ENR) | (rcc::APB4ENR_SYSCFGEN);
  reg(syscfg::PMCR) = (reg(syscfg::PMCR) & ~syscfg::PMCR_EPIS_MASK) | syscfg::PMCR_EPIS_RMII;
  pins_rmii();
  reg(rcc::AHB1ENR) = reg(rcc::AHB1ENR) | (rcc::AHB1ENR_ETH1MACEN | rcc::AHB1ENR_ETH1TXEN | rcc::AHB1ENR_ETH1RXEN);
  read_back(rcc::AHB1ENR);

  e(DMAMR) = e(DMAMR) | (1u);  // SWR: needs the PHY's 50 MHz REF_CLK to complete
  for (std::uint32_t i = 0; (e(DMAMR) & 1u) != 0; ++i)
    if (i > 10'000'000) return false;

  e(DMASBMR) = (1u << 12) | 1u;            // AAL address-aligned beats, FB fixed burst
  e(DMACCR) = 0;                           // DSL = 0: contiguous 16-byte descriptors
  e(DMACTXCR) = (8u << 16);                // TXPBL 8
  e(DMACRXCR) = (8u << 16) | (kBufBytes << 1);  // RXPBL 8, RBSZ
  e(MTLTXQOMR) = (7u << 16) | (2u << 2) | (1u << 1);  // TQS 2 KiB, TXQEN, TSF store-and-forward
  e(MTLRXQOMR) = (7u << 20) | (1u << 5);   // RQS 2 KiB, RSF store-and-forward (no bad frames)

  for (std::uint32_t i = 0; i < kTxDesc; ++i)
    for (auto& w : g_tx_desc[i].d) w = 0;
  for (std::uint32_t i = 0; i < kRxDesc; ++i) rx_give(i);
  e(DMACTXDLAR) = addr(g_tx_desc);
  e(DMACTXRLR) = kTxDesc - 1;
  e(DMACRXDLAR) = addr(g_rx_desc);
  e(DMACRXRLR) = kRxDesc - 1;
  e(DMACRXDTPR) = addr(&g_rx_desc[kRxDesc - 1]);
  rx_next_ = tx_next_ = 0;

  e(MACA0HR) = (1u << 31) | (std::uint32_t{mac[5]} << 8) | mac[4];
  e(MACA0LR) = (std::uint32_t{mac[3]} << 24) | (std::uint32_t{mac[2]} << 16) | (std::uint32_t{mac[1]} << 8) | mac[0];
  e(MACPFR) = 0;  // our unicast address + broadcast; no multicast, not promiscuous

  if (!mdio_write(kBmcr, BMCR_RESET)) return false;
  std::uint32_t v = BMCR_RESET;
  for (std::uint32_t i = 0; (v & BMCR_RESET) != 0; ++i)
    if (i > 100'000 || !mdio_read(kBmcr, v)) return false;
  if (!mdio_write(kBmcr, BMCR_ANEN | BMCR_ANRESTART)) return false;

  e(DMACTXCR) = e(DMACTXCR) | (1u);  // ST
  e(DMACRXCR) = e(DMACRXCR) | (1u);  // SR
  for (std::uint32_t i = 0; i < 3000; ++i) {
    if (poll_link()) return true;
    spin(480'000);  // ~1 ms at 480 MHz
  }
  return false;
}

bool EthMac::poll_link() {
  std::uint32_t bmsr = 0, pscsr = 0;
  // BMSR's link bit latches low: read twice for the current state.
  if (!mdio_read(kBmsr, bmsr) || !mdio_read(kBmsr, bmsr)) return false;
  const bool up = (bmsr & BMSR_LINK) != 0 && (bmsr & BMSR_ANDONE) != 0;
  if (up && !link_ && mdio_read(kPscsr, pscsr)) {
    const std::uint32_t speed = (pscsr >> 2) & 7u;  // 001 10HD, 101 10FD, 010 100HD, 110 100FD
    std::uint32_t cr = e(MACCR) & ~(MACCR_DM | MACCR_FES);
    if ((speed & 4u) != 0) cr |= MACCR_DM;
    if ((speed & 2u) != 0) cr |= MACCR_FES;
    e(MACCR) = cr | MACCR_ACS | MACCR_CST | MACCR_TE | MACCR_RE;
  }
  link_ = up;
  return up;
}

std::int32_t EthMac::receive(std::span<std::uint8_t> buf) {
  for (std::uint32_t tries = 0; tries < kRxDesc; ++tries) {
    Desc& d = g_rx_desc[rx_next_];
    const std::uint32_t d3 = d.d[3];
    if ((d3 & DES3_OWN) != 0) return 0;
    asm volatile("dmb" ::: "memory");
    const std::uint32_t i = rx_next_;
    rx_next_ = (rx_next_ + 1) % kRxDesc;
    std::int32_t result = -1;
    const std::uint32_t len = d3 & 0x7FFFu;
    if ((d3 & RDES3_CTXT) != 0 || (d3 & RDES3_ES) != 0 || (d3 & (RDES3_FD | RDES3_LD)) != (RDES3_FD | RDES3_LD)) {
      ++n_.rx_errors;  // error summary, or a frame spanning buffers (cannot happen below 1536 bytes)
    } else if (len > buf.size()) {
      ++n_.rx_too_big;
    } else {
      for (std::uint32_t k = 0; k < len; ++k) buf[k] = g_rx_buf[i][k];
      ++n_.rx_frames;
      result = static_cast<std::int32_t>(len);
    }
    rx_give(i);
    asm volatile("dsb" ::: "memory");
    e(DMACRXDTPR) = addr(&g_rx_desc[i]);
    if (result >= 0) return result;
  }
  return 0;
}

hal::IoResult EthMac::send(std::span<const std::uint8_t> frame) {
  if (frame.size() > kBufBytes || frame.empty()) return hal::IoResult::Error;
  Desc& d = g_tx_desc[tx_next_];
  if ((d.d[3] & DES3_OWN) != 0) {
    ++n_.tx_busy;
    return hal::IoResult::WouldBlock;
  }
  for (std::size_t k = 0; k < frame.size(); ++k) g_tx_buf[tx_next_][k] = frame[k];
  const auto len = static_cast<std::uint32_t>(frame.size());
  d.d[0] = addr(g_tx_buf[tx_next_]);
  d.d[1] = 0;
  d.d[2] = len;  // B1L; no IOC (polled)
  asm volatile("dmb" ::: "memory");
  d.d[3] = DES3_OWN | TDES3_FD | TDES3_LD | len;  // CIC = 0: checksums are the stack's
  asm volatile("dsb" ::: "memory");
  tx_next_ = (tx_next_ + 1) % kTxDesc;
  e(DMACTXDTPR) = addr(&g_tx_desc[tx_next_]);
  e(DMACSR) = e(DMACSR);  // clear status (polled)
  ++n_.tx_frames;
  return hal::IoResult::Ok;
}

}  // namespace bf::stm32h7
