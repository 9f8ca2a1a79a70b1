// The MCU images' composition, one for every microcontroller board: the NUCLEO-H743ZI production
// image (boards/nucleo-h743zi/main.cpp) and the emulated board (boards/qemu-mps2-an500/
// cell_node_main.cpp) both build this object and call the same three things on it; only the HAL
// instances they hand in differ (FDCAN1 vs the CAN tunnel, the Ethernet MAC vs the LAN9118, the
// H7's flash vs a host file, IWDG vs a stand-in). What stays in each board's main: its clocks and
// pins, starting its watchdog before any wait, and the board's own work between two poll()s
// (FDCAN bus-off recovery and the PHY link on the NUCLEO; WFI and a status line on QEMU).
//
//   McuCell cell(can, link, clock, store, watchdog, robot_ipv4);
//   cell.boot(can_joined);   // record from the store (402 + defaults when unreadable), 502 after a
//                            // watchdog reset, CanBusOff when the controller never joined the bus
//   for (;;) { cell.poll(); board work; }
//
// robot_ipv4: the installation's robot address, used when the stored set names none (a stored
// address wins), so a blank board serves the robot of its documented network (docs/wiring.md).
#pragma once

#include <cstdint>

#include "firmware/runtime/cell_runtime.hpp"

namespace bf::runtime {

template <hal::CanPort Can, hal::DatagramPort Link, hal::Clock Clk, hal::ParamStore Store, hal::Watchdog Wd>
class McuCell {
 public:
  using Runtime = CellRuntime<Can, Link, Clk, Store, Wd>;

  McuCell(Can& can, Link& link, const Clk& clock, Store& store, Wd& wd, std::uint32_t robot_ipv4)
      : robot_ipv4_(robot_ipv4), rt_(can, link, clock, store, wd, options(this)) {}
  McuCell(const McuCell&) = delete;
  McuCell& operator=(const McuCell&) = delete;

  // False when no valid set could be applied (the runtime then runs the defaults).
  bool boot(bool can_joined) {
    const bool ok = rt_.boot();
    if (!can_joined) rt_.raise_fault(Fault::CanBusOff);  // the controller never joined the bus
    return ok;
  }

  // RSI first, then CAN (node + sensor), then timers and the watchdog kick (CellRuntime::poll).
  void poll() { rt_.poll(); }

  const Runtime& runtime() const { return rt_; }
  Runtime& runtime() { return rt_; }

 private:
  static RuntimeOptions options(McuCell* self) {
    RuntimeOptions o;
    o.overrides = Overrides{&board_defaults, self};
    return o;
  }
  static void board_defaults(void* ctx, params::ParamSet& p) {
    const auto* self = static_cast<const McuCell*>(ctx);
    if (p.cell.rsi.robot.ipv4 == 0) p.cell.rsi.robot.ipv4 = self->robot_ipv4_;
  }

  std::uint32_t robot_ipv4_;
  Runtime rt_;
};

}  // namespace bf::runtime
