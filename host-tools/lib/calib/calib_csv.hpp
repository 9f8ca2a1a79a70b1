// The calibration CSV (docs/calibration-csv.md): one static pose per line, a header naming the
// columns A, B, C (deg), Fx, Fy, Fz (N), Tx, Ty, Tz (N*m), optional X, Y, Z (mm); any order,
// case-insensitive; other columns are ignored; '#' starts a comment line.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "host-tools/lib/calib/identify.hpp"

namespace bf::calib {

// Throws std::invalid_argument naming the file line on any malformed input.
std::vector<Sample> read_calib_csv(std::istream& in);
std::vector<Sample> read_calib_csv_file(const std::string& path);

void write_calib_csv(std::ostream& out, const std::vector<Sample>& samples);

// Plain decimal notation only (digits, sign, '.', exponent): strtod would also take hexadecimal
// ("0x10" = 16), "inf" and "nan". The CSV reader and the calib options use it.
bool decimal_text(const std::string& c);

}  // namespace bf::calib
