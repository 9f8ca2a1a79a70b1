// FDCAN1 of the STM32H743 in classic CAN mode behind hal::CanPort (polled: the control loop
// drains the RX FIFO every cycle, so no interrupt latency is involved).
//   init(cfg)       clocks must be on (board), pins PD0 = RX, PD1 = TX (AF9); sets bit timing,
//                   message RAM (fdcan_layout.hpp), accept-all, leaves INIT.
//   send/receive    TX FIFO (16) / RX FIFO0 (32); WouldBlock when full / empty.
//   set_filters     up to 16 standard-ID id/mask filters (Error beyond); the controller is briefly
//                   put in INIT/CCE to rewrite the list (frames in flight may be lost: call it at
//                   start-up or between cycles only).
//   status()        PSR bus state, ECR TEC/REC, counted RX FIFO overflows (IR.RF0L), error frames
//                   (ECR.CEL, which clears on read), bus-off events.
//   poll()          once per cycle: counts the events above and recovers from bus-off: the M_CAN
//                   sets INIT on bus-off; clearing it starts the ISO 11898-1 recovery
//                   (128 x 11 recessive bits) after cfg.bus_off_holdoff_polls cycles.
#pragma once

#include <cstdint>
#include <span>

#include "hal/can.hpp"
#include "hal/stm32h7/fdcan_layout.hpp"

namespace bf::stm32h7 {

struct FdcanConfig {
  std::uint32_t kernel_hz = 80'000'000;  // pll1_q_ck (boards/nucleo-h743zi/clock_tree.cpp)
  std::uint32_t bitrate = 1'000'000;     // the NETCANOEM's 1 Mbit/s
  std::uint32_t sample_permille = 750;   // CiA 301 at 1 Mbit/s
  std::uint32_t bus_off_holdoff_polls = 10;  // control cycles before recovery starts (40 ms at 4 ms)
};

class Fdcan {
 public:
  // The register block and message RAM addresses: FDCAN1's by default; the host tests point
  // them at plain memory (the driver's logic then runs unchanged; hardware behaviour is theirs
  // to play: e.g. setting PSR.BO and CCCR.INIT to stage a bus-off).
  explicit Fdcan(std::uintptr_t regs = fdcan::kRegs1, std::uintptr_t ram = fdcan::kRam1) : regs_(regs), ram_(ram) {}

  // false when no exact bit timing exists for the configuration.
  bool init(const FdcanConfig& cfg);

  hal::IoResult send(const hal::CanFrame& f);
  hal::IoResult receive(hal::CanFrame& f);
  hal::IoResult set_filters(std::span<const hal::CanFilter> filters);
  hal::CanStatus status() const { return status_; }
  void poll();

 private:
  static constexpr std::uint32_t kMaxSpins = 1'000'000;
  bool enter_config();
  bool leave_config();
  volatile std::uint32_t& r(std::uint32_t off) const { return *reinterpret_cast<volatile std::uint32_t*>(regs_ + off); }
  volatile std::uint32_t* ram_word(std::uint32_t word) const {
    return reinterpret_cast<volatile std::uint32_t*>(ram_ + 4 * word);
  }

  std::uintptr_t regs_, ram_;
  FdcanConfig cfg_{};
  fdcan::Layout layout_ = fdcan::default_layout();
  hal::CanStatus status_{};
  std::uint32_t bus_off_polls_ = 0;
  bool was_bus_off_ = false;
};

static_assert(hal::CanPort<Fdcan>);

}  // namespace bf::stm32h7
