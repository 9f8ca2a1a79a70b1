// Hooks the shared Cortex-M7 start-up (startup.cpp) calls; a board overrides the weak defaults.
#pragma once

#include <cstdint>

// Why bf_board_fault was called.
inline constexpr std::uint32_t kFaultHard = 1;          // HardFault / MemManage / BusFault / UsageFault
inline constexpr std::uint32_t kFaultUnexpectedIrq = 2;  // an exception without a handler
inline constexpr std::uint32_t kFaultPureVirtual = 3;

extern "C" {
// After .data/.bss are set up, before static constructors: clocks, caches, MPU.
void bf_board_init();
// main() returned rc.
[[noreturn]] void bf_board_exit(int rc);
// A fault: what (kFault*), the CFSR and the BFAR (0 when not valid).
[[noreturn]] void bf_board_fault(std::uint32_t what, std::uint32_t cfsr, std::uint32_t bfar);
}
