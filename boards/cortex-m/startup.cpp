// Cortex-M7 start-up shared by every MCU board: the core part of the vector table, Reset_Handler
// (.data copy, .bss zero, FPU on, static constructors, main) and the fault handlers.
// No libc crt0 (-nostartfiles). A board adds its peripheral IRQ table in section ".isr_vector.irq"
// (the linker puts it right after the core exceptions) and overrides the weak hooks below.
#include <cstdint>

#include "boards/cortex-m/startup.hpp"

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern void (*__preinit_array_start[])(), (*__preinit_array_end[])();
extern void (*__init_array_start[])(), (*__init_array_end[])();
int main();
[[noreturn]] void Reset_Handler();
void Default_Handler();
void HardFault_Handler();
void NMI_Handler() __attribute__((weak, alias("Default_Handler")));
void MemManage_Handler() __attribute__((weak, alias("HardFault_Handler")));
void BusFault_Handler() __attribute__((weak, alias("HardFault_Handler")));
void UsageFault_Handler() __attribute__((weak, alias("HardFault_Handler")));
void SVC_Handler() __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler() __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
}

namespace {
using Handler = void (*)();
struct CoreVectors {
  const void* initial_sp;
  Handler exceptions[15];
};
volatile std::uint32_t& reg(std::uint32_t a) { return *reinterpret_cast<volatile std::uint32_t*>(a); }
// System control block (ARMv7-M ARM, B3.2.2).
constexpr std::uint32_t kScbVtor = 0xE000ED08, kScbCpacr = 0xE000ED88, kScbCfsr = 0xE000ED28,
                        kScbBfar = 0xE000ED38;
}  // namespace

extern "C" __attribute__((section(".isr_vector"), used)) const CoreVectors g_core_vectors = {
    &_estack,
    {Reset_Handler, NMI_Handler, HardFault_Handler, MemManage_Handler, BusFault_Handler,
     UsageFault_Handler, nullptr, nullptr, nullptr, nullptr, SVC_Handler, DebugMon_Handler, nullptr,
     PendSV_Handler, SysTick_Handler},
};

// no-tree-loop-distribute-patterns: keeps GCC from turning the copy loops into memcpy/memset
// calls, which would run before .data exists.
extern "C" [[noreturn]] __attribute__((optimize("no-tree-loop-distribute-patterns"))) void Reset_Handler() {
  reg(kScbVtor) = reinterpret_cast<std::uint32_t>(&g_core_vectors);
  reg(kScbCpacr) = reg(kScbCpacr) | ((0xFu << 20));  // CP10/CP11 full access: the FPU, before any float code runs
  asm volatile("dsb\n isb" ::: "memory");
  for (std::uint32_t *s = &_sidata, *d = &_sdata; d < &_edata;) *d++ = *s++;
  for (std::uint32_t* d = &_sbss; d < &_ebss;) *d++ = 0;
  bf_board_init();
  for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
  bf_board_exit(main());
}

extern "C" void Default_Handler() { bf_board_fault(kFaultUnexpectedIrq, 0, 0); }
extern "C" void HardFault_Handler() {
  const std::uint32_t cfsr = reg(kScbCfsr);
  bf_board_fault(kFaultHard, cfsr, (cfsr & (1u << 15)) != 0 ? reg(kScbBfar) : 0);  // BFARVALID
}

// Weak defaults: a production board without a console stops here (the watchdog resets it).
extern "C" __attribute__((weak)) void bf_board_init() {}
extern "C" __attribute__((weak)) void bf_board_exit(int) {
  for (;;) asm volatile("wfi");
}
extern "C" __attribute__((weak)) void bf_board_fault(std::uint32_t, std::uint32_t, std::uint32_t) {
  for (;;) asm volatile("wfi");
}

// Pure virtual call: a bug, never a state to continue from.
extern "C" void __cxa_pure_virtual() { bf_board_fault(kFaultPureVirtual, 0, 0); }
