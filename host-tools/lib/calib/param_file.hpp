// The gravity parameters as a text parameter file: one `name = value` per line, '#' comments,
// SI-ish units in the name (docs/gravity-compensation.md lists them). Names:
//   gravity.zero_fx_n  gravity.zero_fy_n  gravity.zero_fz_n  gravity.zero_tx_nm gravity.zero_ty_nm gravity.zero_tz_nm
//   gravity.weight_n   gravity.cog_x_mm   gravity.cog_y_mm   gravity.cog_z_mm
//   gravity.base_tilt_x_deg (phi)  gravity.base_tilt_y_deg (varphi)
//   gravity.sensor_a_deg gravity.sensor_b_deg gravity.sensor_c_deg   (fixed R_fs)
//   gravity.belt_a_deg   gravity.belt_b_deg   gravity.belt_c_deg     (taught R1)
// The device's parameter set (firmware/params, another module) is meant to use the same names.
#pragma once

#include <iosfwd>
#include <string>

#include "host-tools/lib/calib/gravity_model.hpp"

namespace bf::calib {

void write_param_file(std::ostream& out, const GravityParams& p, const std::string& comment = "");
// Reads the gravity.* names (others are ignored: the file may hold the whole device set).
// Throws std::invalid_argument naming the line on malformed input or an unknown gravity.* name.
GravityParams read_param_file(std::istream& in);

}  // namespace bf::calib
