// STM32H743 peripheral interrupt vectors (RM0433 Table 147: 150 lines). The firmware polls every
// peripheral from its main loop, so all of them go to the start-up's Default_Handler (a fault):
// an interrupt that fires was enabled by mistake. SysTick (the time base) is a core exception.
#include "hal/stm32h7/systick_clock.hpp"

extern "C" void Default_Handler();

namespace {
using Handler = void (*)();
constexpr int kIrqLines = 150;
struct IrqTable {
  Handler h[kIrqLines];
};
constexpr IrqTable make_table() {
  IrqTable t{};
  for (auto& h : t.h) h = Default_Handler;
  return t;
}
}  // namespace

extern "C" __attribute__((section(".isr_vector.irq"), used)) const IrqTable g_irq_vectors = make_table();

extern "C" void SysTick_Handler() { bf::stm32h7::SysTickClock::on_tick(); }
