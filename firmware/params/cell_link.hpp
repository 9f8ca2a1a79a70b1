// What the parameter node needs from the cell: take a command, report its state. Defined by the
// cell (firmware/app/cell_status.hpp); the names are kept here so params code and the boards' glue
// say params::CellStatus / params::CellLink as before.
#pragma once

#include "firmware/app/cell_status.hpp"

namespace bf::params {

using app::CellLink;
using app::CellStatus;

}  // namespace bf::params
