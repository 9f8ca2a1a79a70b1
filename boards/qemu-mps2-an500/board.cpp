// QEMU mps2-an500: console and exit status through semihosting, so CI sees test results and
// failures as the emulator's exit status.
#include "boards/cortex-m/semihost.hpp"
#include "boards/cortex-m/startup.hpp"

extern "C" void bf_board_exit(int rc) { bf::semihost::exit(rc); }

extern "C" void bf_board_fault(std::uint32_t what, std::uint32_t cfsr, std::uint32_t bfar) {
  namespace sh = bf::semihost;
  sh::puts(what == kFaultHard ? "!! HardFault CFSR=" : what == kFaultPureVirtual ? "!! pure virtual call" : "!! unexpected exception");
  if (what == kFaultHard) {
    sh::put_hex(cfsr);
    sh::puts(" BFAR=");
    sh::put_hex(bfar);
  }
  sh::puts("\n");
  sh::exit(120 + static_cast<int>(what));
}
