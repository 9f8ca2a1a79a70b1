#include "hal/stm32h7/flash.hpp"

#include "hal/stm32h7/regs.hpp"

namespace bf::stm32h7 {
namespace {
constexpr int kB = static_cast<int>(ParamFlash::kBank);
// Register offsets of bank 2 from the controller's base (regs.hpp gives absolute addresses).
constexpr std::uint32_t off(std::uint32_t abs) { return abs - flash::kBase; }
}  // namespace

bool ParamFlash::unlock() const {
  if ((r(off(flash::CR(kB))) & flash::CR_LOCK) == 0) return true;
  r(off(flash::KEYR(kB))) = flash::kKey1;
  r(off(flash::KEYR(kB))) = flash::kKey2;
  return (r(off(flash::CR(kB))) & flash::CR_LOCK) == 0;
}

void ParamFlash::lock() const { r(off(flash::CR(kB))) = r(off(flash::CR(kB))) | flash::CR_LOCK; }

// Waits until the queued operation is done; false (flags cleared) on any error.
// Bounded (kMaxSpins reads, ~8 s at 480 MHz, twice the datasheet's worst sector erase), calling
// the board's hook every 4096 reads so its watchdog is kicked through an erase; false on expiry.
bool ParamFlash::wait_done() const {
  for (std::uint32_t n = 0; (r(off(flash::SR(kB))) & (flash::SR_QW | flash::SR_BSY | flash::SR_WBNE)) != 0; ++n) {
    if (n > kMaxSpins) return false;
    if ((n & 0xFFFu) == 0 && hook_ != nullptr) hook_(hook_ctx_);
  }
  const std::uint32_t sr = r(off(flash::SR(kB)));
  r(off(flash::CCR(kB))) = sr & (flash::SR_ERRORS | flash::SR_EOP);
  return (sr & flash::SR_ERRORS) == 0;
}

// Cortex-M7 D-cache: invalidate the lines of [addr, addr + len) (32-byte lines).
void ParamFlash::invalidate_dcache(std::uintptr_t addr, std::uint32_t len) const {
  if (!map_.dcache) return;
  dsb();
  for (std::uintptr_t a = addr & ~std::uintptr_t{31}; a < addr + len; a += 32)
    reg(core::SCB_DCIMVAC) = static_cast<std::uint32_t>(a);
  dsb();
  isb();
}

std::uintptr_t ParamFlash::address(std::uint8_t sector, std::uint32_t offset) const {
  return map_.bank2 + kSectors[sector] * flash::kSectorBytes + offset;
}

bool ParamFlash::erase(std::uint8_t sector) {
  if (sector > 1 || !unlock()) return false;
  r(off(flash::CCR(kB))) = flash::SR_ERRORS | flash::SR_EOP;
  r(off(flash::CR(kB))) = flash::CR_SER | flash::CR_PSIZE_X64 | flash::cr_snb(kSectors[sector]);
  r(off(flash::CR(kB))) = r(off(flash::CR(kB))) | (flash::CR_START);
  const bool ok = wait_done();
  r(off(flash::CR(kB))) = r(off(flash::CR(kB))) & (~(flash::CR_SER | flash::CR_START));
  lock();
  invalidate_dcache(address(sector, 0), flash::kSectorBytes);
  return ok;
}

bool ParamFlash::program(std::uint8_t sector, std::uint32_t offset, std::span<const std::uint8_t> in) {
  if (sector > 1 || in.size() != flash::kFlashWordBytes || offset % flash::kFlashWordBytes != 0 ||
      offset + flash::kFlashWordBytes > flash::kSectorBytes || !unlock())
    return false;
  r(off(flash::CCR(kB))) = flash::SR_ERRORS | flash::SR_EOP;
  r(off(flash::CR(kB))) = flash::CR_PG | flash::CR_PSIZE_X64;
  isb();
  dsb();
  // The 256-bit word is written as eight 32-bit stores; the flash starts programming when the
  // write buffer holds a full flash word (no FW needed).
  volatile std::uint32_t* dst = reinterpret_cast<volatile std::uint32_t*>(address(sector, offset));
  for (std::uint32_t i = 0; i < flash::kFlashWordBytes / 4; ++i) {
    const std::uint32_t w = static_cast<std::uint32_t>(in[4 * i]) | static_cast<std::uint32_t>(in[4 * i + 1]) << 8 |
                            static_cast<std::uint32_t>(in[4 * i + 2]) << 16 | static_cast<std::uint32_t>(in[4 * i + 3]) << 24;
    dst[i] = w;
  }
  dsb();
  const bool ok = wait_done();
  r(off(flash::CR(kB))) = r(off(flash::CR(kB))) & (~flash::CR_PG);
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
