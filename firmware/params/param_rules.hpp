// Cross-field rules a whole parameter set must satisfy before it becomes active: the cell's own
// validation (app::validate: controller structure incl. monotone base points, delta_off <
// delta_on, the eq. 21 stability bound for the configured stiffness, reference inside the
// working range, limits, timing, selection matrix) plus this node's CANopen settings.
#pragma once

#include "firmware/faults/faults.hpp"
#include "firmware/params/param_set.hpp"

namespace bf::params {

// Fault::None when the set may become active; otherwise the reason (InvalidParameter,
// UnstableGains, ReferenceOutOfRange).
Fault validate(const ParamSet& p);

}  // namespace bf::params
