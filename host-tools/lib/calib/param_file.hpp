// The gravity parameters as a text parameter file, named exactly as the device's parameter table
// (firmware/params/param_table.hpp, docs/parameters.md) names them, arrays as comma lists:
//   gravity.zero = fx, fy, fz, tx, ty, tz      N, N*m (sensor frame)   0x2300:01..06
//   gravity.weight_n = g                       N                       0x2301
//   gravity.cog_mm = x, y, z                   mm (sensor frame)       0x2302:01..03
//   gravity.base_tilt_x_deg = phi              deg                     0x2303
//   gravity.base_tilt_y_deg = varphi           deg                     0x2304
//   gravity.sensor_abc_deg = A, B, C           deg (fixed R_fs)        0x2305:01..03
//   belt.abc_deg = A, B, C                     deg (taught R1)         0x2306:01..03
// One `name = value` per line, '#' comments. Single elements ("gravity.cog_mm[2] = 85") are read
// too. The same values can be written to a device with `beltforce param set NAME V0,V1,...`;
// param_commands() spells that command line out.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "host-tools/lib/calib/gravity_model.hpp"

namespace bf::calib {

// Which rows a file or command line carries: the identified ones always; the two frames only when
// they are known (given on the command line), so pasting a load line never erases a device's
// taught belt frame or sensor mounting with zeros.
struct ParamRows {
  bool sensor_abc = true;
  bool belt_abc = true;
};

void write_param_file(std::ostream& out, const GravityParams& p, const std::string& comment = "", const ParamRows& rows = {});
// Reads the names above (others are ignored: the file may hold the whole device set). Throws
// std::invalid_argument naming the line on malformed input or an unknown gravity.* name.
GravityParams read_param_file(std::istream& in);

// "set gravity.zero 1.2,-0.8,... then set gravity.weight_n 45 then ..." for `beltforce param`.
std::string param_commands(const GravityParams& p, const ParamRows& rows = {});

// Every value outside its parameter-table range ("gravity.zero[1] = 20000 is outside -10000..10000
// N (1-3), N*m (4-6)"), or non-finite; empty when all fit (what the device would accept).
std::vector<std::string> range_problems(const GravityParams& p, const ParamRows& rows = {});

}  // namespace bf::calib
