// Fixed-point firmware compensation (firmware/sensing/gravity_compensation) against the double
// model on random poses: a noise-free simulated sensor reads gravity + zero drift + a known
// contact wrench; both compensate it; the difference is the firmware's arithmetic error.
#pragma once

#include <cstdint>

#include "host-tools/lib/calib/gravity_model.hpp"

namespace bf::calib {

struct FixedCheck {
  double max_force_err_n = 0;     // max over poses and axes of |T_F_c(fixed) - T_F_c(double)|
  double max_torque_err_nm = 0;
  double max_contact_err_n = 0;   // max |T_F_c(fixed) - true contact force| (includes input rounding)
  int poses = 0;
};

// Random parameters (weight 5-200 N, CoG +-150 mm, zero drift +-5 N / +-0.3 N*m, tilts +-5 deg or
// ceiling, random sensor-in-flange and belt frames), random poses and contact wrenches (+-60 N,
// +-3 N*m in the belt frame). Deterministic for a seed.
FixedCheck check_fixed_against_double(int poses, std::uint64_t seed);

// fx::sincos_deg against std::sin/std::cos at every Q15.16 angle of one turn [0, 360) deg: the
// wrap is exact, so this is the maximum error over every possible input. Returns max |error|.
double trig_max_error_exhaustive();

}  // namespace bf::calib
