// libFuzzer: the calibration CSV reader (host-tools/lib/calib/calib_csv: `beltforce calib --csv`,
// docs/calibration-csv.md), a file from a spreadsheet, a logger or a hand edit: any bytes.
// Invariants (a break is a crash): read_calib_csv either throws its documented
// std::invalid_argument with a message (any other exception escapes and is a crash too), or
// returns samples whose values are all finite, whose angles A, B, C are within +-360 deg, whose
// lines are increasing data lines of the file, and every value of which was written as a plain
// decimal (no hexadecimal, inf or nan: the line it names holds at least nine plain decimal cells).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "host-tools/lib/calib/calib_csv.hpp"

namespace {

// The file's lines as the reader numbers them (std::getline on '\n').
std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (at < s.size()) {
    const auto nl = s.find('\n', at);
    out.push_back(s.substr(at, nl == std::string::npos ? std::string::npos : nl - at));
    if (nl == std::string::npos) break;
    at = nl + 1;
  }
  return out;
}

// A plain decimal as the format allows it: [+-]digits[.digits][(e|E)[+-]digits], or with the
// digits after the point only (".5", "5.").
bool plain_decimal(const std::string& c) {
  std::size_t i = 0;
  if (i < c.size() && (c[i] == '+' || c[i] == '-')) ++i;
  std::size_t digits = 0;
  while (i < c.size() && c[i] >= '0' && c[i] <= '9') ++i, ++digits;
  if (i < c.size() && c[i] == '.') {
    ++i;
    while (i < c.size() && c[i] >= '0' && c[i] <= '9') ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < c.size() && (c[i] == 'e' || c[i] == 'E')) {
    ++i;
    if (i < c.size() && (c[i] == '+' || c[i] == '-')) ++i;
    std::size_t e = 0;
    while (i < c.size() && c[i] >= '0' && c[i] <= '9') ++i, ++e;
    if (e == 0) return false;
  }
  return i == c.size();
}

// Cells of a line that are plain decimals (blanks, a '\r' and surrounding double quotes aside).
int decimal_cells(const std::string& line) {
  int n = 0;
  std::size_t at = 0;
  while (at <= line.size()) {
    const auto comma = line.find(',', at);
    std::string c = line.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    auto blank = [](char ch) { return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n' || ch == '\v' || ch == '\f'; };
    while (!c.empty() && blank(c.back())) c.pop_back();
    while (!c.empty() && blank(c.front())) c.erase(0, 1);
    if (c.size() >= 2 && c.front() == '"' && c.back() == '"') {
      c = c.substr(1, c.size() - 2);
      while (!c.empty() && blank(c.back())) c.pop_back();
      while (!c.empty() && blank(c.front())) c.erase(0, 1);
    }
    if (plain_decimal(c)) ++n;
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  return n;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1024) size = 1024;  // a dozen poses: every rule of the format, and a fast target
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  std::vector<bf::calib::Sample> got;
  try {
    got = bf::calib::read_calib_csv(in);
  } catch (const std::invalid_argument& e) {
    if (e.what() == nullptr || e.what()[0] == '\0') __builtin_trap();
    return 0;
  }
  const std::vector<std::string> lines = lines_of(text);
  int last = 0;
  for (const auto& s : got) {
    if (s.line <= last || s.line > static_cast<int>(lines.size())) __builtin_trap();
    last = s.line;
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(s.abc_deg[k]) || std::fabs(s.abc_deg[k]) > 360.0) __builtin_trap();
      if (!std::isfinite(s.xyz_mm[k])) __builtin_trap();
    }
    for (int k = 0; k < 6; ++k)
      if (!std::isfinite(s.wrench[k])) __builtin_trap();
    // its line holds the nine required values as plain decimals at least
    if (decimal_cells(lines[static_cast<std::size_t>(s.line - 1)]) < 9) __builtin_trap();
  }
  return 0;
}
