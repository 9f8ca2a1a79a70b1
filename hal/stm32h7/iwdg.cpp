#include "hal/stm32h7/iwdg.hpp"

#include "hal/stm32h7/regs.hpp"

namespace bf::stm32h7 {

bool Iwdg::start(std::uint32_t timeout_ms) {
  std::uint32_t pr = 0, rlr = 0;
  if (!iwdg_divider(timeout_ms, pr, rlr)) return false;
  reg(iwdg::KR) = iwdg::kKeyStart;   // starts LSI and the counter
  reg(iwdg::KR) = iwdg::kKeyUnlock;  // PR/RLR writable
  reg(iwdg::PR) = pr;
  reg(iwdg::RLR) = rlr;
  // PVU, RVU, WVU: the values reached the LSI domain (a few LSI periods; bounded: a watchdog that
  // never takes its values reports failure instead of hanging the board).
  for (std::uint32_t n = 0; (reg(iwdg::SR) & 0x7u) != 0; ++n)
    if (n > 10'000'000u) return false;
  reg(iwdg::KR) = iwdg::kKeyReload;
  return true;
}

void Iwdg::kick() { reg(iwdg::KR) = iwdg::kKeyReload; }

bool Iwdg::caused_last_reset() {
  if (!checked_) {
    was_iwdg_ = (reg(rcc::RSR) & rcc::RSR_IWDG1RSTF) != 0;
    reg(rcc::RSR) = rcc::RSR_RMVF;
    checked_ = true;
  }
  return was_iwdg_;
}

}  // namespace bf::stm32h7
