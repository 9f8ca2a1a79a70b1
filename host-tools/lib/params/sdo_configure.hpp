// Brings a running device's parameter set to a wanted one over SDO, as a commissioning PLC or
// `beltforce param set` would: every writable Config value of the table is read (upload) and
// written (download) where it differs. Used by `beltforce sim cell --realtime --no-spawn` for a
// device that runs already (the emulated MCU), which cannot be handed a parameter file.
// Cross-checked rows may refuse a value until another row has changed: refused writes are retried
// (up to 3 passes over what is left) and the rest reported with their abort.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "firmware/params/param_set.hpp"
#include "host-tools/lib/params/can_link.hpp"

namespace bf::params::host {

struct SdoConfigureReport {
  unsigned read = 0, written = 0;
  std::vector<std::string> changed;  // "cell.cycle_us = 12000", in the order written
  std::vector<std::string> refused;  // "cell.x = v: 0x06090030 value range exceeded"
};

SdoConfigureReport configure_over_sdo(CanLink& link, std::uint8_t node, const ParamSet& want, int timeout_ms = 1000);

}  // namespace bf::params::host
