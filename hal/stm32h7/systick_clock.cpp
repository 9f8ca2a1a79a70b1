#include "hal/stm32h7/systick_clock.hpp"

#include "hal/stm32h7/regs.hpp"

namespace bf::stm32h7 {

void SysTickClock::start(std::uint32_t core_hz) {
  core_hz_ = core_hz;
  reload_ = core_hz / 1000 - 1;
  reg(core::SYST_RVR) = reload_;
  reg(core::SYST_CVR) = 0;
  reg(core::SYST_CSR) = core::SYST_CSR_CLKSOURCE | core::SYST_CSR_TICKINT | core::SYST_CSR_ENABLE;
}

void SysTickClock::on_tick() { ms_ = ms_ + 1; }

std::uint64_t SysTickClock::now_ns() const {
  std::uint64_t ms = 0;
  std::uint32_t cvr = 0;
  do {  // a tick between the two reads would mix an old count with a new fraction
    ms = ms_;
    cvr = reg(core::SYST_CVR);
  } while (ms != ms_);
  const std::uint64_t cycles_into_ms = reload_ - cvr;
  return ms * 1'000'000u + cycles_into_ms * 1'000'000'000u / core_hz_;
}

}  // namespace bf::stm32h7
