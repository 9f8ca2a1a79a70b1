// The emulated board's clock: SysTick at 4 kHz (0.25 ms) on mps2-an500's 25 MHz SYSCLK (QEMU's
// model), for the images' idle WFI and a monotonic ns time. systick_start() once; now_ns()
// anywhere (ISR-safe reads). This file defines SysTick_Handler: an image that links it must not
// define its own.
#pragma once

#include <cstdint>

namespace bf::mps2 {

void systick_start();
std::uint64_t now_ns();

// The semihosting command line after the image name (QEMU -append), NUL-terminated in buf;
// "" when there is none.
void cmdline_args(char* buf, std::uint32_t size);

// now_ns() as the hal::Clock the runtime takes (the NUCLEO's is hal/stm32h7's SysTickClock).
struct BoardClock {
  std::uint64_t now_ns() const { return mps2::now_ns(); }
};

}  // namespace bf::mps2
