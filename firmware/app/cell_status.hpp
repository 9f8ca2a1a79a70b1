// What the cell reports and takes: a command in, its state out. The parameter node (firmware/params)
// and the boards' glue talk to a cell through this; it lives in app so app needs nothing of params
// (the layering is params -> app, see docs/layers.md). Checked at compile time.
#pragma once

#include <concepts>
#include <cstdint>

#include "firmware/app/cell_config.hpp"
#include "firmware/app/cell_state_machine.hpp"
#include "firmware/faults/faults.hpp"

namespace bf::app {

struct CellStatus {
  CellState state = CellState::Idle;
  bool correcting = false;        // APPROACH, FORCE, RETRACT, FAULT retracting: not-live parameters locked
  Fault latched = Fault::None;
  fx::q16 force_n{};              // compensated normal force
  fx::q16 correction_mm{};        // accumulated correction along the force axis
  fx::q16 f_ref_now_n{};          // ramped reference in use
  std::uint16_t loop_us = 0, loop_max_us = 0;
  std::uint32_t overruns = 0;
  // The robot program's commands (<BfCmd>): carried out / refused or malformed (0x3009, 0x300A).
  std::uint32_t robot_commands = 0, robot_commands_refused = 0;
  std::uint16_t passes_learnt = 0;  // the learnt feedforward's passes (0x300B)
  const FaultLog* faults = nullptr;  // occurrence counters: new occurrences go to 0x1003 and EMCY
};

template <class T>
concept CellLink = requires(T& cell, const Command& cmd) {
  { cell.command(cmd) } -> std::same_as<bool>;  // false: refused in the present state
  { cell.status() } -> std::same_as<CellStatus>;
};

}  // namespace bf::app
