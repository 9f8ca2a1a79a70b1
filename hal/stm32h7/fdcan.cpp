#include "hal/stm32h7/fdcan.hpp"

#include "hal/stm32h7/regs.hpp"

namespace bf::stm32h7 {
using namespace fdcan;

// The INIT handshakes are bounded (kMaxSpins register reads, far above the few kernel clocks the
// M_CAN needs): a controller that never acknowledges (no kernel clock, a dead transceiver holding
// the bus) must not hang the board before its watchdog is kicked again; the caller faults.
bool Fdcan::enter_config() {
  r(CCCR) = r(CCCR) | (CCCR_INIT);
  for (std::uint32_t n = 0; (r(CCCR) & CCCR_INIT) == 0; ++n)
    if (n > kMaxSpins) return false;
  r(CCCR) = r(CCCR) | (CCCR_CCE);  // configuration change enable (only while INIT)
  return true;
}

bool Fdcan::leave_config() {
  r(CCCR) = r(CCCR) & (~(CCCR_CCE));
  r(CCCR) = r(CCCR) & (~(CCCR_INIT));
  for (std::uint32_t n = 0; (r(CCCR) & CCCR_INIT) != 0; ++n)
    if (n > kMaxSpins) return false;
  return true;
}

bool Fdcan::init(const FdcanConfig& cfg) {
  const BitTiming bt = bit_timing(cfg.kernel_hz, cfg.bitrate, cfg.sample_permille);
  if (bt.brp == 0) return false;
  cfg_ = cfg;
  if (!enter_config()) return false;
  // Classic CAN only (FDOE = BRSE = 0); automatic retransmission on (DAR = 0); TXP: pause two
  // bit times after each own frame so the NETCANOEM's burst of replies is never starved.
  r(CCCR) = (r(CCCR) & ~(CCCR_FDOE | CCCR_BRSE | CCCR_DAR)) | CCCR_TXP;
  r(NBTP) = nbtp(bt);
  // Message RAM: clear FDCAN1's share, then place the sections.
  for (std::uint32_t w = 0; w < layout_words(layout_); ++w) *ram_word(w) = 0;
  r(SIDFC) = sidfc(layout_, 0);
  r(XIDFC) = 0;
  r(GFC) = gfc(0);
  r(RXF0C) = rxf0c(layout_);
  r(RXF1C) = 0;
  r(RXBC) = 0;
  r(RXESC) = 0;  // 8-byte data fields
  r(TXESC) = 0;
  r(TXBC) = txbc(layout_);
  r(TXEFC) = 0;
  r(IE) = 0;  // polled
  r(IR) = 0xFFFFFFFFu;
  if (!leave_config()) return false;
  status_ = {};
  return true;
}

hal::IoResult Fdcan::send(const hal::CanFrame& f) {
  if (f.dlc > 8) return hal::IoResult::Error;
  if ((r(CCCR) & CCCR_INIT) != 0) return hal::IoResult::WouldBlock;  // bus-off / recovering
  const std::uint32_t fqs = r(TXFQS);
  if ((fqs & TXFQS_TFQF) != 0) return hal::IoResult::WouldBlock;
  const std::uint32_t put = (fqs >> 16) & 0x1Fu;
  const Element e = tx_element(f);
  volatile std::uint32_t* dst = ram_word(layout_.tx_words + put * kElementWords);
  for (std::uint32_t i = 0; i < kElementWords; ++i) dst[i] = e.w[i];
  r(TXBAR) = 1u << put;
  return hal::IoResult::Ok;
}

hal::IoResult Fdcan::receive(hal::CanFrame& f) {
  const std::uint32_t s = r(RXF0S);
  if ((s & 0x7Fu) == 0) return hal::IoResult::WouldBlock;
  const std::uint32_t get = (s >> 8) & 0x3Fu;
  Element e;
  const volatile std::uint32_t* src = ram_word(layout_.rx0_words + get * kElementWords);
  for (std::uint32_t i = 0; i < kElementWords; ++i) e.w[i] = src[i];
  r(RXF0A) = get;  // acknowledge: frees the element
  f = rx_frame(e);
  return hal::IoResult::Ok;
}

hal::IoResult Fdcan::set_filters(std::span<const hal::CanFilter> filters) {
  if (filters.size() > kMaxFilters) return hal::IoResult::Error;
  for (const auto& flt : filters)
    if (flt.id > 0x7FFu || flt.mask > 0x7FFu) return hal::IoResult::Error;  // standard IDs only
  if (!enter_config()) return hal::IoResult::Error;
  const auto n = static_cast<std::uint32_t>(filters.size());
  for (std::uint32_t i = 0; i < n; ++i) *ram_word(layout_.std_filter_words + i) = std_filter(filters[i]);
  r(SIDFC) = sidfc(layout_, n);
  r(GFC) = gfc(n);
  return leave_config() ? hal::IoResult::Ok : hal::IoResult::Error;
}

void Fdcan::poll() {
  const std::uint32_t ir = r(IR);
  r(IR) = ir & (IR_RF0L | IR_BO | IR_EP | IR_EW | IR_PEA);  // write 1 to clear what we counted
  if ((ir & IR_RF0L) != 0) ++status_.rx_overflows;
  const std::uint32_t ecr = r(ECR);  // reading clears CEL
  status_.error_frames += cel(ecr);
  status_.tx_errors = tec(ecr);
  status_.rx_errors = rec(ecr);
  const std::uint32_t psr = r(PSR);
  status_.state = bus_state(psr);
  const bool bus_off = (psr & PSR_BO) != 0;
  if (bus_off && !was_bus_off_) {
    ++status_.bus_off_count;
    bus_off_polls_ = 0;
  }
  was_bus_off_ = bus_off;
  // Bus-off: the M_CAN has set INIT. Clearing it (after a hold-off, so a shorted bus is not
  // hammered) starts the recovery sequence; the BO flag clears when it completes.
  if (bus_off && (r(CCCR) & CCCR_INIT) != 0 && ++bus_off_polls_ >= cfg_.bus_off_holdoff_polls) {
    r(CCCR) = r(CCCR) & (~(CCCR_CCE | CCCR_INIT));
    bus_off_polls_ = 0;
  }
}

}  // namespace bf::stm32h7
