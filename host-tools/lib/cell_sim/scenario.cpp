#include "host-tools/lib/cell_sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "host-tools/lib/params/param_text.hpp"
#include "host-tools/lib/text/key_value.hpp"

namespace bf::cellsim {

namespace {

struct Field {
  std::function<void(const std::string&)> set;
};

double parse_number(const std::string& v, double lo, double hi) {
  std::size_t used = 0;
  double d = 0;
  try {
    d = std::stod(v, &used);
  } catch (...) {
    throw std::invalid_argument("'" + v + "' is not a number");
  }
  if (used != v.size() || !std::isfinite(d)) throw std::invalid_argument("'" + v + "' is not a number");
  if (d < lo || d > hi) {
    std::ostringstream m;
    m << v << " is outside [" << lo << ", " << hi << "]";
    throw std::invalid_argument(m.str());
  }
  return d;
}

// The time of a timed line: its first word, seconds of cell time, >= 0. `rest` gets the remainder.
double parse_action_time(const std::string& v, std::string& rest) {
  const auto sp = v.find_first_of(" \t");
  const std::string word = v.substr(0, sp);
  rest = sp == std::string::npos ? "" : text::trim(v.substr(sp));
  std::size_t used = 0;
  double t = 0;
  try {
    t = std::stod(word, &used);
  } catch (...) {
    used = 0;
  }
  if (used == 0 || used != word.size() || !std::isfinite(t)) throw std::invalid_argument("time '" + word + "' is not a number (s of cell time)");
  if (t < 0) throw std::invalid_argument("time " + word + " s is negative");
  return t;
}

// `T NAME VALUE [UNIT]`: NAME as `beltforce param list` prints it, VALUE in the entry's unit
// (an optional trailing unit must be the entry's own).
ScenarioAction parse_write(const std::string& v) {
  ScenarioAction a;
  a.kind = ScenarioAction::Kind::Write;
  std::string rest;
  a.t_s = parse_action_time(v, rest);
  a.text = rest;
  const auto sp = rest.find_first_of(" \t");
  if (rest.empty() || sp == std::string::npos) throw std::invalid_argument("expected 'TIME NAME VALUE', got '" + v + "'");
  const params::host::Entry& e = params::host::resolve(rest.substr(0, sp));  // throws: unknown name
  std::string value = text::trim(rest.substr(sp));
  if (e.row != nullptr && !e.row->unit.empty() && params::host::entry_type(e) != params::PType::Str) {
    const std::string unit(e.row->unit);
    const auto last = value.find_last_of(" \t");
    if (last != std::string::npos && text::trim(value.substr(last)) == unit) value = text::trim(value.substr(0, last));
  }
  try {
    a.bytes = params::host::parse_wire(e, value);
  } catch (const std::exception& ex) {
    throw std::invalid_argument(e.name + ": " + ex.what());
  }
  a.name = e.name;
  a.index = e.index;
  a.sub = e.sub;
  return a;
}

// `T WORD`: enable, disable, approach, retract, reset, tare (the write of its command object).
ScenarioAction parse_command(const std::string& v) {
  ScenarioAction a;
  a.kind = ScenarioAction::Kind::Command;
  std::string rest;
  a.t_s = parse_action_time(v, rest);
  a.text = rest;
  if (rest.empty()) throw std::invalid_argument(std::string("expected 'TIME WORD' (") + params::host::kCommandWords + ")");
  const params::host::CommandWrite c = params::host::command_write(rest);
  a.name = c.entry->name;
  a.index = c.entry->index;
  a.sub = c.entry->sub;
  a.bytes = params::host::wire_bytes(*c.entry, c.value);
  return a;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& origin, const std::string& base_dir) {
  Scenario s;
  std::map<std::string, Field> fields;
  auto num = [&](const char* key, double& dst, double lo, double hi) {
    fields[key] = {[&dst, lo, hi](const std::string& v) { dst = parse_number(v, lo, hi); }};
  };
  fields["name"] = {[&](const std::string& v) { s.name = v; }};
  fields["profile"] = {[&](const std::string& v) {
    s.profile_path = (!v.empty() && v[0] == '/') || base_dir.empty() ? v : base_dir + "/" + v;
  }};
  fields["cycle_ms"] = {[&](const std::string& v) {
    const double d = parse_number(v, 4, 12);
    if (d != 4 && d != 12) throw std::invalid_argument("the RSI cycle is 4 or 12 ms");
    s.cycle_ms = static_cast<int>(d);
  }};
  num("f_ref_n", s.f_ref_n, 0, 30);
  num("f_ref_ramp_n_s", s.f_ref_ramp_n_s, 0.1, 1000);
  num("feed_speed_mm_s", s.feed_speed_mm_s, 0.5, 200);
  num("belt_speed_m_s", s.belt_speed_m_s, 1, 60);
  num("approach_gap_mm", s.approach_gap_mm, 0, 20);
  num("dwell_s", s.dwell_s, 0, 10);
  num("stiffness_n_mm", s.stiffness_n_mm, 0.05, 1000);
  num("configured_stiffness_n_mm", s.configured_stiffness_n_mm, 0, 1000);
  num("t_s_ms", s.t_s_ms, 0, 100);
  num("t_d_ms", s.t_d_ms, 0, 100);
  fields["delay_cycles"] = {[&](const std::string& v) { s.delay_cycles = static_cast<int>(parse_number(v, 0, 10)); }};
  num("deviation_mm", s.deviation_mm, 0, 2);
  num("positioning_error_mm", s.positioning_error_mm, 0, 2);
  num("sensor_noise_n", s.sensor_noise_n, 0, 10);
  num("residual_mean_n", s.residual_mean_n, -10, 10);
  num("residual_std_n", s.residual_std_n, 0, 10);
  num("process_noise_n", s.process_noise_n, 0, 10);
  num("tool_mass_kg", s.tool_mass_kg, 0, 20);
  num("presentation_b_deg", s.presentation_b_deg, -90, 90);
  num("removal_at_ref_mm", s.removal_at_ref_mm, 1e-6, 5);
  num("contact_length_mm", s.contact_length_mm, 0.1, 100);
  num("max_total_correction_mm", s.max_total_correction_mm, 0.1, 100);
  auto word = [&](const char* key, std::string& dst, std::vector<std::string> allowed) {
    fields[key] = {[&dst, allowed, key](const std::string& v) {
      std::string list;
      for (const auto& a : allowed) {
        if (v == a) {
          dst = v;
          return;
        }
        list += (list.empty() ? "" : ", ") + a;
      }
      throw std::invalid_argument(std::string(key) + " is one of " + list);
    }};
  };
  // Realism keys (docs/cell-simulation.md): ranges cover what a bench would sweep.
  word("fluctuation_at_sensor", s.fluctuation_at_sensor, {"off", "on"});
  num("contact_exponent", s.contact_exponent, 1.0, 2.0);
  num("edge_ramp_mm", s.edge_ramp_mm, 0, 30);
  num("edge_min_fraction", s.edge_min_fraction, 0.05, 1);
  num("belt_age_s", s.belt_age_s, 0, 36000);
  num("wear_tau_s", s.wear_tau_s, 0, 36000);
  num("wear_removal_loss", s.wear_removal_loss, 0, 0.9);
  num("wear_stiffness_change", s.wear_stiffness_change, -0.5, 0.5);
  num("belt_length_mm", s.belt_length_mm, 500, 10000);
  num("joint_impulse_n", s.joint_impulse_n, 0, 20);
  num("joint_width_mm", s.joint_width_mm, 1, 200);
  num("belt_speed_drop_pct", s.belt_speed_drop_pct, 0, 30);
  num("belt_speed_tau_ms", s.belt_speed_tau_ms, 1, 5000);
  num("stiffness_step_pct", s.stiffness_step_pct, -90, 200);
  num("stiffness_step_at_mm", s.stiffness_step_at_mm, 0, 1000);
  word("servo", s.servo, {"off", "first", "second"});
  fields["passes"] = {[&](const std::string& v) { s.passes = static_cast<int>(parse_number(v, 1, 50)); }};
  word("pass_learning", s.pass_learning, {"off", "on"});
  num("servo_tau_ms", s.servo_tau_ms, 0.1, 200);
  num("servo_wn_hz", s.servo_wn_hz, 1, 60);  // stable on the 1.2 ms sub-steps of a 12 ms direct run
  num("servo_zeta", s.servo_zeta, 0.1, 2);
  num("servo_delay_ms", s.servo_delay_ms, 0, 100);
  // PID gains as the device's control.kp0 / ki0 / kd0 take them (0..10; a negative gain pushes the
  // wrong way); the firmware's eq. 21 check still refuses a Kp too large for the stiffness.
  num("pid_kp", s.pid_kp, 0, 10);
  num("pid_ki", s.pid_ki, 0, 10);
  num("pid_kd", s.pid_kd, 0, 10);
  fields["seed"] = {[&](const std::string& v) { s.seed = static_cast<std::uint64_t>(parse_number(v, 0, 4e9)); }};
  fields["speed_gain"] = {[&](const std::string& v) {
    if (v != "on" && v != "off" && v != "both") throw std::invalid_argument("speed_gain is on, off or both");
    s.speed_gain = v;
  }};
  fields["model"] = {[&](const std::string& v) {
    if (v != "firmware" && v != "direct") throw std::invalid_argument("model is firmware or direct");
    s.model = v;
  }};
  fields["commands_from"] = {[&](const std::string& v) {
    if (v != "plc" && v != "robot") throw std::invalid_argument("commands_from is plc or robot");
    s.commands_from = v;
  }};
  fields["controllers"] = {[&](const std::string& v) {
    s.controllers.clear();
    std::stringstream ss(v);
    std::string item;
    while (std::getline(ss, item, ',')) {
      item = text::trim(item);
      if (item != "dual" && item != "fc1" && item != "traditional" && item != "pid_a" && item != "pid_b" && item != "pid")
        throw std::invalid_argument("unknown controller '" + item + "' (dual, fc1, traditional, pid_a, pid_b, pid)");
      s.controllers.push_back(item);
    }
    if (s.controllers.empty()) throw std::invalid_argument("no controller named");
  }};

  std::string where_now;  // FILE:LINE of the line being parsed (the actions keep it)
  fields["param_write"] = {[&](const std::string& v) {
    ScenarioAction a = parse_write(v);
    a.origin = where_now;
    s.actions.push_back(std::move(a));
  }};
  fields["command"] = {[&](const std::string& v) {
    ScenarioAction a = parse_command(v);
    a.origin = where_now;
    s.actions.push_back(std::move(a));
  }};

  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::string key, value;
    const text::LineKind kind = text::split_key_value(line, key, value);
    if (kind == text::LineKind::Blank) continue;
    where_now = origin + ":" + std::to_string(n);
    const std::string where = where_now + ": ";
    if (kind == text::LineKind::Malformed) throw ScenarioError(where + "expected 'key = value', got '" + line + "'");
    auto it = fields.find(key);
    if (it == fields.end()) throw ScenarioError(where + "unknown key '" + key + "' (docs/cell-simulation.md lists them)");
    if (value.empty()) throw ScenarioError(where + "key '" + key + "': missing value");
    try {
      it->second.set(value);
    } catch (const std::exception& ex) {
      throw ScenarioError(where + "key '" + key + "': " + ex.what());
    }
  }
  if (s.profile_path.empty()) throw ScenarioError(origin + ": no 'profile' given (the blade profile CSV)");
  std::stable_sort(s.actions.begin(), s.actions.end(), [](const ScenarioAction& a, const ScenarioAction& b) { return a.t_s < b.t_s; });
  check_actions_runnable(s, origin);
  return s;
}

std::string realism_summary(const Scenario& s) {
  std::ostringstream o;
  o.precision(3);
  if (s.fluctuation_at_sensor == "on") o << "; fluctuation at the sensor";
  if (s.contact_exponent != 1.0) o << "; contact F ~ p^" << s.contact_exponent;
  if (s.edge_ramp_mm > 0) o << "; edge cut-in/off over " << s.edge_ramp_mm << " mm from " << s.edge_min_fraction << " of the area";
  if (s.wear_tau_s > 0)
    o << "; belt wear tau " << s.wear_tau_s << " s (removal -" << 100 * s.wear_removal_loss << " %, stiffness "
      << (s.wear_stiffness_change >= 0 ? "+" : "") << 100 * s.wear_stiffness_change << " %), belt age " << s.belt_age_s << " s";
  if (s.joint_impulse_n > 0) o << "; belt joint " << s.joint_impulse_n << " N over " << s.joint_width_mm << " mm every " << s.belt_length_mm << " mm of belt";
  if (s.belt_speed_drop_pct > 0) o << "; belt speed -" << s.belt_speed_drop_pct << " % at F_ref";
  if (s.stiffness_step_pct != 0) o << "; stiffness step " << s.stiffness_step_pct << " % at s = " << s.stiffness_step_at_mm << " mm";
  if (s.servo == "first") o << "; servo first order tau " << s.servo_tau_ms << " ms";
  if (s.servo == "second") o << "; servo second order " << s.servo_wn_hz << " Hz, zeta " << s.servo_zeta;
  if (s.servo != "off") o << ", delay " << s.servo_delay_ms << " ms";
  const std::string r = o.str();
  return r.empty() ? "" : "Realism (docs/cell-simulation.md): " + r.substr(2) + ".";
}

void check_actions_runnable(const Scenario& s, const std::string& origin) {
  if (s.commands_from == "robot" && s.model != "firmware")
    throw ScenarioError(origin + ": key 'commands_from': robot needs model = firmware (the direct model has no RSI link)");
  if (s.actions.empty() || s.model == "firmware") return;
  const ScenarioAction& a = s.actions.front();
  throw ScenarioError(a.origin + ": key '" + (a.kind == ScenarioAction::Kind::Write ? "param_write" : "command") +
                      "': needs model = firmware (" + origin + " sets model = " + s.model +
                      "; writes and commands go to the firmware's CANopen node)");
}

Scenario load_scenario(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ScenarioError(path + ": cannot open scenario file");
  std::stringstream ss;
  ss << f.rdbuf();
  const auto slash = path.find_last_of('/');
  return parse_scenario(ss.str(), path, slash == std::string::npos ? "." : path.substr(0, slash));
}

}  // namespace bf::cellsim
