#include "host-tools/lib/calib/calib_csv.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace bf::calib {
namespace {

// Column name -> where it goes: 0..2 abc, 3..8 wrench, 9..11 xyz.
constexpr std::array<const char*, 12> kColumns{"a", "b", "c", "fx", "fy", "fz", "tx", "ty", "tz", "x", "y", "z"};
constexpr std::array<const char*, 12> kColumnDisplay{"A", "B", "C", "Fx", "Fy", "Fz", "Tx", "Ty", "Tz", "X", "Y", "Z"};
constexpr int kRequired = 9;

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A cell without its surrounding double quotes (spreadsheets quote what they export).
std::string unquote(std::string c) {
  if (c.size() >= 2 && c.front() == '"' && c.back() == '"') c = trim(c.substr(1, c.size() - 2));
  return c;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(unquote(trim(cell)));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}



std::string at(int line) { return "line " + std::to_string(line); }

}  // namespace

bool decimal_text(const std::string& c) {
  for (char ch : c)
    if (!((ch >= '0' && ch <= '9') || ch == '+' || ch == '-' || ch == '.' || ch == 'e' || ch == 'E')) return false;
  return true;
}

std::vector<Sample> read_calib_csv(std::istream& in) {
  std::string raw;
  int line_no = 0;
  std::array<int, 12> col{};
  col.fill(-1);
  std::size_t n_fields = 0;
  bool have_header = false;
  std::vector<Sample> out;
  while (std::getline(in, raw)) {
    ++line_no;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    if (line_no == 1 && raw.rfind("\xEF\xBB\xBF", 0) == 0) raw.erase(0, 3);  // a UTF-8 byte-order mark (spreadsheet export)
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split(line);
    if (!have_header) {
      if (line.find(',') == std::string::npos && (line.find(';') != std::string::npos || line.find('\t') != std::string::npos))
        throw std::invalid_argument(at(line_no) + ": the fields are separated by " +
                                    (line.find(';') != std::string::npos ? std::string("';'") : std::string("tabs")) +
                                    "; the file must use ',' (docs/calibration-csv.md)");
      for (std::size_t i = 0; i < f.size(); ++i) {
        const std::string name = lower(f[i]);
        for (std::size_t k = 0; k < kColumns.size(); ++k)
          if (name == kColumns[k]) {
            if (col[k] >= 0)
              throw std::invalid_argument(at(line_no) + ": column '" + kColumnDisplay[k] + "' appears twice in the header");
            col[k] = static_cast<int>(i);
          }
      }
      for (int k = 0; k < kRequired; ++k)
        if (col[static_cast<std::size_t>(k)] < 0)
          throw std::invalid_argument(at(line_no) + ": header lacks column '" + kColumnDisplay[static_cast<std::size_t>(k)] +
                                      "' (need A,B,C,Fx,Fy,Fz,Tx,Ty,Tz; see docs/calibration-csv.md)");
      n_fields = f.size();
      have_header = true;
      continue;
    }
    if (f.size() != n_fields)
      throw std::invalid_argument(at(line_no) + ": " + std::to_string(f.size()) + " fields, the header has " +
                                  std::to_string(n_fields));
    std::array<double, 12> v{};
    for (std::size_t k = 0; k < kColumns.size(); ++k) {
      if (col[k] < 0) continue;
      const std::string& cell = f[static_cast<std::size_t>(col[k])];
      char* end = nullptr;
      errno = 0;
      const double d = std::strtod(cell.c_str(), &end);
      if (cell.empty() || !decimal_text(cell) || end != cell.c_str() + cell.size() || errno == ERANGE)
        throw std::invalid_argument(at(line_no) + ", column '" + kColumnDisplay[k] + "': '" + cell + "' is not a decimal number");
      if (!std::isfinite(d))
        throw std::invalid_argument(at(line_no) + ", column '" + kColumnDisplay[k] + "': '" + cell + "' is not finite");
      if (k < 3 && std::fabs(d) > 360.0)
        throw std::invalid_argument(at(line_no) + ", column '" + kColumnDisplay[k] + "': " + cell + " deg is outside +-360 deg");
      v[k] = d;
    }
    Sample s;
    s.abc_deg = {v[0], v[1], v[2]};
    s.wrench << v[3], v[4], v[5], v[6], v[7], v[8];
    s.xyz_mm = {v[9], v[10], v[11]};
    s.line = line_no;
    out.push_back(s);
  }
  if (!have_header) throw std::invalid_argument("no header line (need A,B,C,Fx,Fy,Fz,Tx,Ty,Tz)");
  return out;
}

std::vector<Sample> read_calib_csv_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot open '" + path + "'");
  try {
    return read_calib_csv(in);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

void write_calib_csv(std::ostream& out, const std::vector<Sample>& samples) {
  out << "X,Y,Z,A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n";
  char buf[256];
  for (const Sample& s : samples) {
    std::snprintf(buf, sizeof buf, "%.3f,%.3f,%.3f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.6f,%.6f,%.6f\n", s.xyz_mm.x(),
                  s.xyz_mm.y(), s.xyz_mm.z(), s.abc_deg.x(), s.abc_deg.y(), s.abc_deg.z(), s.wrench[0], s.wrench[1],
                  s.wrench[2], s.wrench[3], s.wrench[4], s.wrench[5]);
    out << buf;
  }
}

}  // namespace bf::calib
