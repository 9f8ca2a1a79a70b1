// The few STM32H743 registers the drivers use, written out by hand (no vendor headers).
// Addresses and bit positions: RM0433 Rev 8 ("STM32H742, STM32H743/753 and STM32H750 reference
// manual"); the section of each block is named beside it. Only what is used is here.
#pragma once

#include <cstdint>

namespace bf::stm32h7 {

inline volatile std::uint32_t& reg(std::uint32_t addr) { return *reinterpret_cast<volatile std::uint32_t*>(addr); }
// Reads a register and discards the value: after enabling a peripheral clock in RCC, the
// read-back makes sure the enable took effect before the peripheral's first access (RM0433 §8.5.10).
inline void read_back(std::uint32_t addr) {
  const std::uint32_t v = reg(addr);
  (void)v;
}
// Memory barriers (ARMv7-M A3.8.3): DSB completes outstanding memory accesses, ISB flushes the
// pipeline. Compiler barriers only when this code is built for the host (driver logic tests).
inline void dsb() {
#if defined(__ARM_ARCH)
  asm volatile("dsb" ::: "memory");
#else
  asm volatile("" ::: "memory");
#endif
}
inline void isb() {
#if defined(__ARM_ARCH)
  asm volatile("isb" ::: "memory");
#else
  asm volatile("" ::: "memory");
#endif
}

// Busy-waits about n core cycles (not for timing anything precise).
inline void spin(std::uint32_t n) {
  for (std::uint32_t i = 0; i < n; ++i) asm volatile("nop");
}

// --- RCC, §8.7 (base 0x5802_4400) -------------------------------------------------------------
namespace rcc {
inline constexpr std::uint32_t kBase = 0x58024400;
inline constexpr std::uint32_t CR = kBase + 0x000, CFGR = kBase + 0x010, D1CFGR = kBase + 0x018,
                               D2CFGR = kBase + 0x01C, D3CFGR = kBase + 0x020, PLLCKSELR = kBase + 0x028,
                               PLLCFGR = kBase + 0x02C, PLL1DIVR = kBase + 0x030, D2CCIP1R = kBase + 0x050,
                               CSR = kBase + 0x074, AHB1ENR = kBase + 0x0D8, AHB2ENR = kBase + 0x0DC,
                               AHB4ENR = kBase + 0x0E0, APB1HENR = kBase + 0x0EC, APB4ENR = kBase + 0x0F4,
                               RSR = kBase + 0x0D0;
// CR
inline constexpr std::uint32_t CR_HSEON = 1u << 16, CR_HSERDY = 1u << 17, CR_HSEBYP = 1u << 18,
                               CR_PLL1ON = 1u << 24, CR_PLL1RDY = 1u << 25;
// CFGR: SW[2:0], SWS[5:3]; 3 = PLL1
inline constexpr std::uint32_t CFGR_SW_PLL1 = 3u, CFGR_SWS_MASK = 7u << 3, CFGR_SWS_PLL1 = 3u << 3;
// AHB1ENR: Ethernet MAC and its DMA clocks
inline constexpr std::uint32_t AHB1ENR_ETH1MACEN = 1u << 15, AHB1ENR_ETH1TXEN = 1u << 16, AHB1ENR_ETH1RXEN = 1u << 17;
// AHB2ENR: D2 SRAMs (SRAM3 holds the Ethernet DMA descriptors and buffers)
inline constexpr std::uint32_t AHB2ENR_SRAM1EN = 1u << 29, AHB2ENR_SRAM2EN = 1u << 30, AHB2ENR_SRAM3EN = 1u << 31;
// AHB4ENR: GPIOA..K = bits 0..10
inline constexpr std::uint32_t ahb4enr_gpio(char port) { return 1u << (port - 'A'); }
inline constexpr std::uint32_t APB1HENR_FDCANEN = 1u << 8;
inline constexpr std::uint32_t APB4ENR_SYSCFGEN = 1u << 1;
// RSR: reset flags; IWDG1RSTF = bit 26, RMVF = bit 16 (write 1 to clear the flags)
inline constexpr std::uint32_t RSR_RMVF = 1u << 16, RSR_IWDG1RSTF = 1u << 26;
// D2CCIP1R: FDCANSEL[29:28] 01 = pll1_q_ck
inline constexpr std::uint32_t D2CCIP1R_FDCANSEL_MASK = 3u << 28, D2CCIP1R_FDCANSEL_PLL1Q = 1u << 28;
}  // namespace rcc

// --- PWR, §6.8 (base 0x5802_4800) -------------------------------------------------------------
namespace pwr {
inline constexpr std::uint32_t kBase = 0x58024800;
inline constexpr std::uint32_t CR3 = kBase + 0x00C, CSR1 = kBase + 0x004, D3CR = kBase + 0x018;
inline constexpr std::uint32_t CR3_LDOEN = 1u << 1, CR3_SCUEN = 1u << 2;
inline constexpr std::uint32_t CSR1_ACTVOSRDY = 1u << 13;
inline constexpr std::uint32_t D3CR_VOSRDY = 1u << 13, D3CR_VOS_MASK = 3u << 14, D3CR_VOS_SCALE1 = 3u << 14;
}  // namespace pwr

// --- SYSCFG, §12.3 (base 0x5800_0400): PWRCR.ODEN selects VOS0 (overdrive) on top of VOS1 ------
namespace syscfg {
inline constexpr std::uint32_t kBase = 0x58000400;
inline constexpr std::uint32_t PMCR = kBase + 0x004, PWRCR = kBase + 0x02C;
inline constexpr std::uint32_t PWRCR_ODEN = 1u << 0;
// PMCR.EPIS[23:21]: Ethernet PHY interface, 100 = RMII (set before the MAC clock is enabled)
inline constexpr std::uint32_t PMCR_EPIS_MASK = 7u << 21, PMCR_EPIS_RMII = 4u << 21;
}  // namespace syscfg

// --- Embedded flash, §4.9 (base 0x5200_2000; bank 2 registers at +0x100) -----------------------
namespace flash {
inline constexpr std::uint32_t kBase = 0x52002000;
inline constexpr std::uint32_t ACR = kBase + 0x000;
inline constexpr std::uint32_t KEYR(int bank) { return kBase + (bank == 1 ? 0x004u : 0x104u); }
inline constexpr std::uint32_t CR(int bank) { return kBase + (bank == 1 ? 0x00Cu : 0x10Cu); }
inline constexpr std::uint32_t SR(int bank) { return kBase + (bank == 1 ? 0x010u : 0x110u); }
inline constexpr std::uint32_t CCR(int bank) { return kBase + (bank == 1 ? 0x014u : 0x114u); }
inline constexpr std::uint32_t kKey1 = 0x45670123, kKey2 = 0xCDEF89AB;
// ACR: LATENCY[3:0] wait states, WRHIGHFREQ[5:4] programming delay
inline constexpr std::uint32_t acr(std::uint32_t latency, std::uint32_t wrhighfreq) { return latency | (wrhighfreq << 4); }
// CR: LOCK, PG, SER, PSIZE[5:4] (3 = x64), FW (force write of a partial flash word), START, SNB[10:8]
inline constexpr std::uint32_t CR_LOCK = 1u << 0, CR_PG = 1u << 1, CR_SER = 1u << 2, CR_PSIZE_X64 = 3u << 4,
                               CR_FW = 1u << 6, CR_START = 1u << 7;
inline constexpr std::uint32_t cr_snb(std::uint32_t sector) { return (sector & 7u) << 8; }
// SR: BSY, WBNE (write buffer not empty), QW (operation queued), EOP and the error flags 17..26
inline constexpr std::uint32_t SR_BSY = 1u << 0, SR_WBNE = 1u << 1, SR_QW = 1u << 2, SR_EOP = 1u << 16;
inline constexpr std::uint32_t SR_ERRORS = 0x07EE0000u;  // WRPERR PGSERR STRBERR INCERR OPERR RDPERR RDSERR SNECCERR DBECCERR
inline constexpr std::uint32_t kBank1 = 0x08000000, kBank2 = 0x08100000, kSectorBytes = 128 * 1024;
inline constexpr std::uint32_t kFlashWordBytes = 32;  // 256-bit flash word, the programming unit
}  // namespace flash

// --- IWDG1, §45.4 (base 0x5800_4800) ------------------------------------------------------------
namespace iwdg {
inline constexpr std::uint32_t kBase = 0x58004800;
inline constexpr std::uint32_t KR = kBase + 0x00, PR = kBase + 0x04, RLR = kBase + 0x08, SR = kBase + 0x0C;
inline constexpr std::uint32_t kKeyStart = 0xCCCC, kKeyReload = 0xAAAA, kKeyUnlock = 0x5555;
inline constexpr std::uint32_t kLsiHz = 32000;
}  // namespace iwdg

// --- GPIO, §11.4 (GPIOA base 0x5802_0000, 0x400 apart) ------------------------------------------
namespace gpio {
inline constexpr std::uint32_t base(char port) { return 0x58020000u + 0x400u * static_cast<std::uint32_t>(port - 'A'); }
inline constexpr std::uint32_t MODER = 0x00, OTYPER = 0x04, OSPEEDR = 0x08, PUPDR = 0x0C, IDR = 0x10, ODR = 0x14,
                               BSRR = 0x18, AFRL = 0x20, AFRH = 0x24;
}  // namespace gpio

// --- FDCAN1, §56.5 (registers at 0x4000_A000, message RAM at 0x4000_AC00, 10 KiB shared) -----
namespace fdcan {
inline constexpr std::uint32_t kBase1 = 0x4000A000, kMessageRam = 0x4000AC00, kMessageRamBytes = 10 * 1024;
inline constexpr std::uint32_t ECR = 0x040, PSR = 0x044, CCCR = 0x018, NBTP = 0x01C, DBTP = 0x00C, TEST = 0x010,
                               IR = 0x050, IE = 0x054, GFC = 0x080, SIDFC = 0x084, XIDFC = 0x088, RXF0C = 0x0A0,
                               RXF0S = 0x0A4, RXF0A = 0x0A8, RXESC = 0x0BC, TXBC = 0x0C0, TXFQS = 0x0C4,
                               TXESC = 0x0C8, TXBAR = 0x0D0, TXEFC = 0x0F0, RXF1C = 0x0B0, RXBC = 0x0AC;
// CCCR
inline constexpr std::uint32_t CCCR_INIT = 1u << 0, CCCR_CCE = 1u << 1, CCCR_DAR = 1u << 6, CCCR_FDOE = 1u << 8,
                               CCCR_BRSE = 1u << 9, CCCR_TXP = 1u << 14;
// PSR: LEC[2:0], ACT[4:3], EP, EW, BO
inline constexpr std::uint32_t PSR_LEC_MASK = 7u, PSR_EP = 1u << 5, PSR_EW = 1u << 6, PSR_BO = 1u << 7;
// ECR: TEC[7:0], REC[14:8], RP, CEL[23:16] (CAN error logging: counts errors, saturates at 255, clears on read)
// IR flags used here
inline constexpr std::uint32_t IR_RF0N = 1u << 0, IR_RF0L = 1u << 3, IR_BO = 1u << 25, IR_EP = 1u << 23,
                               IR_EW = 1u << 24, IR_PEA = 1u << 27;
// TXFQS: TFQF (queue full) bit 21, TFQPI[20:16] put index
inline constexpr std::uint32_t TXFQS_TFQF = 1u << 21;
// RXF0S: F0FL[6:0] fill level, F0GI[13:8] get index, RF0L bit 25
}  // namespace fdcan

// --- Cortex-M7 core: SCB caches, MPU, SysTick (ARMv7-M ARM B3.2, B3.5, B3.3) --------------------
namespace core {
inline constexpr std::uint32_t SCB_CCR = 0xE000ED14, SCB_CCSIDR = 0xE000ED80, SCB_CSSELR = 0xE000ED84,
                               SCB_ICIALLU = 0xE000EF50, SCB_DCISW = 0xE000EF60, SCB_DCCMVAC = 0xE000EF68,
                               SCB_DCIMVAC = 0xE000EF5C;
inline constexpr std::uint32_t CCR_DC = 1u << 16, CCR_IC = 1u << 17;
inline constexpr std::uint32_t MPU_CTRL = 0xE000ED94, MPU_RNR = 0xE000ED98, MPU_RBAR = 0xE000ED9C, MPU_RASR = 0xE000EDA0;
inline constexpr std::uint32_t SYST_CSR = 0xE000E010, SYST_RVR = 0xE000E014, SYST_CVR = 0xE000E018;
inline constexpr std::uint32_t SYST_CSR_ENABLE = 1u << 0, SYST_CSR_TICKINT = 1u << 1, SYST_CSR_CLKSOURCE = 1u << 2;
}  // namespace core

}  // namespace bf::stm32h7
