#include "host-tools/lib/calib/param_file.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace bf::calib {
namespace {


std::vector<std::pair<std::string, double*>> fields(GravityParams& p) {
  return {{"gravity.zero_fx_n", &p.f0[0]},         {"gravity.zero_fy_n", &p.f0[1]},
          {"gravity.zero_fz_n", &p.f0[2]},         {"gravity.zero_tx_nm", &p.m0[0]},
          {"gravity.zero_ty_nm", &p.m0[1]},        {"gravity.zero_tz_nm", &p.m0[2]},
          {"gravity.weight_n", &p.weight_n},       {"gravity.cog_x_mm", &p.cog_mm[0]},
          {"gravity.cog_y_mm", &p.cog_mm[1]},      {"gravity.cog_z_mm", &p.cog_mm[2]},
          {"gravity.base_tilt_x_deg", &p.tilt_x_deg}, {"gravity.base_tilt_y_deg", &p.tilt_y_deg},
          {"gravity.sensor_a_deg", &p.sensor_abc_deg[0]}, {"gravity.sensor_b_deg", &p.sensor_abc_deg[1]},
          {"gravity.sensor_c_deg", &p.sensor_abc_deg[2]}, {"gravity.belt_a_deg", &p.belt_abc_deg[0]},
          {"gravity.belt_b_deg", &p.belt_abc_deg[1]},     {"gravity.belt_c_deg", &p.belt_abc_deg[2]}};
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

}  // namespace

void write_param_file(std::ostream& out, const GravityParams& p, const std::string& comment) {
  out << "# beltforce gravity compensation parameters (docs/gravity-compensation.md)\n";
  if (!comment.empty()) out << "# " << comment << "\n";
  GravityParams copy = p;
  char buf[128];
  for (const auto& [name, value] : fields(copy)) {
    std::snprintf(buf, sizeof buf, "%s = %.6f\n", name.c_str(), *value);
    out << buf;
  }
}

GravityParams read_param_file(std::istream& in) {
  GravityParams p;
  auto table = fields(p);
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string s = trim(raw);
    if (s.empty() || s[0] == '#') continue;
    const auto eq = s.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("line " + std::to_string(line) + ": expected 'name = value'");
    const std::string name = trim(s.substr(0, eq)), value = trim(s.substr(eq + 1));
    if (name.rfind("gravity.", 0) != 0) continue;
    double* target = nullptr;
    for (auto& [n, ptr] : table)
      if (n == name) target = ptr;
    if (!target) throw std::invalid_argument("line " + std::to_string(line) + ": unknown parameter '" + name + "'");
    char* end = nullptr;
    errno = 0;
    const double d = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE || !std::isfinite(d))
      throw std::invalid_argument("line " + std::to_string(line) + ": '" + value + "' is not a finite number");
    *target = d;
  }
  return p;
}

}  // namespace bf::calib
