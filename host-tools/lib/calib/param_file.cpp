#include "host-tools/lib/calib/param_file.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <istream>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "firmware/params/param_table.hpp"
#include "host-tools/lib/text/key_value.hpp"

namespace bf::calib {
namespace {

struct Field {
  const char* name;
  std::vector<double*> values;
};

std::vector<Field> fields(GravityParams& p) {
  return {{"gravity.zero", {&p.f0[0], &p.f0[1], &p.f0[2], &p.m0[0], &p.m0[1], &p.m0[2]}},
          {"gravity.weight_n", {&p.weight_n}},
          {"gravity.cog_mm", {&p.cog_mm[0], &p.cog_mm[1], &p.cog_mm[2]}},
          {"gravity.base_tilt_x_deg", {&p.tilt_x_deg}},
          {"gravity.base_tilt_y_deg", {&p.tilt_y_deg}},
          {"gravity.sensor_abc_deg", {&p.sensor_abc_deg[0], &p.sensor_abc_deg[1], &p.sensor_abc_deg[2]}},
          {"belt.abc_deg", {&p.belt_abc_deg[0], &p.belt_abc_deg[1], &p.belt_abc_deg[2]}}};
}

bool carried(const Field& f, const ParamRows& rows) {
  const std::string n = f.name;
  if (n == "gravity.sensor_abc_deg") return rows.sensor_abc;
  if (n == "belt.abc_deg") return rows.belt_abc;
  return true;
}

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", v);
  return buf;
}

std::string joined(const Field& f, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < f.values.size(); ++i) s += (i ? sep : "") + number(*f.values[i]);
  return s;
}

double parse_number(const std::string& text, int line) {
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(d))
    throw std::invalid_argument("line " + std::to_string(line) + ": '" + text + "' is not a finite number");
  return d;
}

}  // namespace

void write_param_file(std::ostream& out, const GravityParams& p, const std::string& comment, const ParamRows& rows) {
  out << "# beltforce gravity compensation parameters (docs/gravity-compensation.md)\n";
  if (!comment.empty()) out << "# " << comment << "\n";
  GravityParams copy = p;
  for (const Field& f : fields(copy))
    if (carried(f, rows)) out << f.name << " = " << joined(f, ", ") << "\n";
}

std::string param_commands(const GravityParams& p, const ParamRows& rows) {
  GravityParams copy = p;
  std::string s;
  for (const Field& f : fields(copy))
    if (carried(f, rows)) s += std::string(s.empty() ? "" : " then ") + "set " + f.name + " " + joined(f, ",");
  return s;
}

std::vector<std::string> range_problems(const GravityParams& p, const ParamRows& rows) {
  std::vector<std::string> out;
  GravityParams copy = p;
  for (const Field& f : fields(copy)) {
    if (!carried(f, rows)) continue;
    const params::ParamDef* row = nullptr;
    for (const auto& r : params::kParamTable)
      if (r.name == f.name) row = &r;
    if (row == nullptr) {
      out.push_back(std::string(f.name) + ": not in the parameter table");
      continue;
    }
    const double lo = static_cast<double>(row->min) / 65536.0, hi = static_cast<double>(row->max) / 65536.0;  // Q15.16 rows
    for (std::size_t i = 0; i < f.values.size(); ++i) {
      const double v = *f.values[i];
      if (std::isfinite(v) && v >= lo && v <= hi) continue;
      char buf[200];
      std::snprintf(buf, sizeof buf, "%s%s = %.6g is outside %.6g..%.6g %s", f.name,
                    f.values.size() > 1 ? ("[" + std::to_string(i) + "]").c_str() : "", v, lo, hi, std::string(row->unit).c_str());
      out.push_back(buf);
    }
  }
  return out;
}

GravityParams read_param_file(std::istream& in) {
  GravityParams p;
  auto table = fields(p);
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string s = text::trim(raw);
    if (s.empty() || s[0] == '#') continue;
    const auto eq = s.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("line " + std::to_string(line) + ": expected 'name = value'");
    std::string name = text::trim(s.substr(0, eq));
    const std::string value = text::trim(s.substr(eq + 1));
    if (name.rfind("gravity.", 0) != 0 && name.rfind("belt.abc_deg", 0) != 0) continue;
    // "name[k]" addresses one element.
    long element = -1;
    if (const auto br = name.find('['); br != std::string::npos && name.back() == ']') {
      char* end = nullptr;
      const std::string idx = name.substr(br + 1, name.size() - br - 2);
      element = std::strtol(idx.c_str(), &end, 10);
      if (idx.empty() || *end != '\0' || element < 0)
        throw std::invalid_argument("line " + std::to_string(line) + ": bad element index in '" + name + "'");
      name = name.substr(0, br);
    }
    Field* f = nullptr;
    for (auto& t : table)
      if (name == t.name) f = &t;
    if (!f) throw std::invalid_argument("line " + std::to_string(line) + ": unknown parameter '" + name + "'");
    if (element >= 0) {
      if (static_cast<std::size_t>(element) >= f->values.size())
        throw std::invalid_argument("line " + std::to_string(line) + ": '" + name + "' has " +
                                    std::to_string(f->values.size()) + " elements");
      *f->values[static_cast<std::size_t>(element)] = parse_number(value, line);
      continue;
    }
    std::vector<std::string> parts;
    std::stringstream ss(value);
    for (std::string part; std::getline(ss, part, ',');) parts.push_back(text::trim(part));
    if (parts.size() != f->values.size())
      throw std::invalid_argument("line " + std::to_string(line) + ": '" + name + "' wants " +
                                  std::to_string(f->values.size()) + " value(s), got " + std::to_string(parts.size()));
    for (std::size_t i = 0; i < parts.size(); ++i) *f->values[i] = parse_number(parts[i], line);
  }
  return p;
}

}  // namespace bf::calib
