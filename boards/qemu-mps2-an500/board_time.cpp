#include "boards/qemu-mps2-an500/board_time.hpp"

#include "boards/cortex-m/semihost.hpp"

namespace {
constexpr std::uint32_t kSysTickHz = 25'000'000;
constexpr std::uint32_t kReload = kSysTickHz / 4000;  // 0.25 ms
volatile std::uint64_t g_ticks = 0;
volatile std::uint32_t& reg(std::uint32_t a) { return *reinterpret_cast<volatile std::uint32_t*>(a); }
}  // namespace

// WFI between 0.25 ms wake-ups rather than spinning on the LAN9118: a guest polling MMIO without
// pause starves QEMU's I/O thread (measured in rsi_node_main.cpp: replies a cycle late).
extern "C" void SysTick_Handler() { g_ticks = g_ticks + 1; }

namespace bf::mps2 {

void systick_start() {
  reg(0xE000E014) = kReload - 1;  // SYST_RVR
  reg(0xE000E018) = 0;            // SYST_CVR
  reg(0xE000E010) = 7;            // CLKSOURCE | TICKINT | ENABLE
}

// Whole ticks from the interrupt plus the elapsed part of the current one; the tick count is read
// around the counter so a wrap between the reads is not mistaken.
std::uint64_t now_ns() {
  for (;;) {
    const std::uint64_t t0 = g_ticks;
    const std::uint32_t c = reg(0xE000E018);
    if (g_ticks == t0) return t0 * 250'000u + static_cast<std::uint64_t>(kReload - 1 - c) * 40u;  // 40 ns per cycle
  }
}

void cmdline_args(char* buf, std::uint32_t size) {
  if (size == 0) return;
  buf[0] = '\0';
  if (semihost::cmdline(buf, size) <= 0) {
    buf[0] = '\0';
    return;
  }
  std::uint32_t i = 0;
  while (buf[i] != '\0' && buf[i] != ' ') ++i;  // the image name
  while (buf[i] == ' ') ++i;
  std::uint32_t j = 0;
  while (buf[i] != '\0') buf[j++] = buf[i++];
  buf[j] = '\0';
}

}  // namespace bf::mps2
