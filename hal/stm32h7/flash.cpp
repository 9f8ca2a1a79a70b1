#include "hal/stm32h7/flash.hpp"

#include "hal/stm32h7/regs.hpp"

namespace bf::stm32h7 {
namespace {

constexpr int kB = static_cast<int>(ParamFlash::kBank);

bool unlock() {
  if ((reg(flash::CR(kB)) & flash::CR_LOCK) == 0) return true;
  reg(flash::KEYR(kB)) = flash::kKey1;
  reg(flash::KEYR(kB)) = flash::kKey2;
  return (reg(flash::CR(kB)) & flash::CR_LOCK) == 0;
}

void lock() { reg(flash::CR(kB)) = reg(flash::CR(kB)) | flash::CR_LOCK; }

// Waits until the queued operation is done; false (flags cleared) on any error.
bool wait_done() {
  while ((reg(flash::SR(kB)) & (flash::SR_QW | flash::SR_BSY | flash::SR_WBNE)) != 0) {
  }
  const std::uint32_t sr = reg(flash::SR(kB));
  reg(flash::CCR(kB)) = sr & (flash::SR_ERRORS | flash::SR_EOP);
  return (sr & flash::SR_ERRORS) == 0;
}

// Cortex-M7 D-cache: invalidate the lines of [addr, addr + len) (32-byte lines).
void invalidate_dcache(std::uint32_t addr, std::uint32_t len) {
  asm volatile("dsb" ::: "memory");
  for (std::uint32_t a = addr & ~31u; a < addr + len; a += 32) reg(core::SCB_DCIMVAC) = a;
  asm volatile("dsb\n isb" ::: "memory");
}

}  // namespace

std::uint32_t ParamFlash::address(std::uint8_t sector, std::uint32_t offset) {
  return flash::kBank2 + kSectors[sector] * flash::kSectorBytes + offset;
}

bool ParamFlash::erase(std::uint8_t sector) {
  if (sector > 1 || !unlock()) return false;
  reg(flash::CCR(kB)) = flash::SR_ERRORS | flash::SR_EOP;
  reg(flash::CR(kB)) = flash::CR_SER | flash::CR_PSIZE_X64 | flash::cr_snb(kSectors[sector]);
  reg(flash::CR(kB)) = reg(flash::CR(kB)) | (flash::CR_START);
  const bool ok = wait_done();
  reg(flash::CR(kB)) = reg(flash::CR(kB)) & (~(flash::CR_SER | flash::CR_START));
  lock();
  invalidate_dcache(address(sector, 0), flash::kSectorBytes);
  return ok;
}

bool ParamFlash::program(std::uint8_t sector, std::uint32_t offset, std::span<const std::uint8_t> in) {
  if (sector > 1 || in.size() != flash::kFlashWordBytes || offset % flash::kFlashWordBytes != 0 ||
      offset + flash::kFlashWordBytes > flash::kSectorBytes || !unlock())
    return false;
  reg(flash::CCR(kB)) = flash::SR_ERRORS | flash::SR_EOP;
  reg(flash::CR(kB)) = flash::CR_PG | flash::CR_PSIZE_X64;
  asm volatile("isb\n dsb" ::: "memory");
  // The 256-bit word is written as eight 32-bit stores; the flash starts programming when the
  // write buffer holds a full flash word (no FW needed).
  volatile std::uint32_t* dst = reinterpret_cast<volatile std::uint32_t*>(address(sector, offset));
  for (std::uint32_t i = 0; i < flash::kFlashWordBytes / 4; ++i) {
    const std::uint32_t w = static_cast<std::uint32_t>(in[4 * i]) | static_cast<std::uint32_t>(in[4 * i + 1]) << 8 |
                            static_cast<std::uint32_t>(in[4 * i + 2]) << 16 | static_cast<std::uint32_t>(in[4 * i + 3]) << 24;
    dst[i] = w;
  }
  asm volatile("dsb" ::: "memory");
  const bool ok = wait_done();
  reg(flash::CR(kB)) = reg(flash::CR(kB)) & (~flash::CR_PG);
  lock();
  invalidate_dcache(address(sector, offset), flash::kFlashWordBytes);
  return ok;
}

bool ParamFlash::read(std::uint8_t sector, std::uint32_t offset, std::span<std::uint8_t> out) const {
  if (sector > 1 || offset > flash::kSectorBytes || out.size() > flash::kSectorBytes - offset) return false;
  const volatile std::uint8_t* src = reinterpret_cast<const volatile std::uint8_t*>(address(sector, offset));
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = src[i];
  return true;
}

}  // namespace bf::stm32h7
