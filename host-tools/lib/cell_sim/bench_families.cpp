#include "host-tools/lib/cell_sim/bench_families.hpp"

#include <sstream>

#include "host-tools/lib/text/key_value.hpp"

namespace bf::cellsim {

const std::vector<BenchFamily>& bench_families() {
  // The base is realistic.scn: 15 N/mm, 0.2 mm deviation, 20 mm/s, 4 ms. The families at those
  // values repeat `default` on purpose (a series reads 5, 15, 30, 60 N/mm); the bench runs a
  // scenario equal to an earlier one only once. The stiffness families keep the cell configured
  // for the base wheel (configured_stiffness_n_mm = 15: cell.contact_stiffness_n_per_mm), as a
  // user configures once: the product must cope with the wheel it gets, as the once-tuned PID must.
  static const std::vector<BenchFamily> f{
      {"default", "", "realistic.scn as it is"},
      // 15 N compresses a 5 N/mm wheel 3 mm: the integrator widens the robot's POSCORR envelope
      // (5 mm in the base: the approach gap, the compression and the deviation exceed it).
      {"stiffness_5", "stiffness_n_mm = 5\nconfigured_stiffness_n_mm = 15\nmax_total_correction_mm = 10\n", "a soft (foam) contact wheel, POSCORR envelope 10 mm"},
      {"stiffness_15", "stiffness_n_mm = 15\n", "the base's rubber wheel (= default)"},
      {"stiffness_30", "stiffness_n_mm = 30\nconfigured_stiffness_n_mm = 15\n", "a harder wheel"},
      {"stiffness_60", "stiffness_n_mm = 60\nconfigured_stiffness_n_mm = 15\n", "a hard wheel or a platen"},
      {"deviation_0.2", "deviation_mm = 0.2\n", "blade deviation peak 0.2 mm (= default)"},
      {"deviation_0.5", "deviation_mm = 0.5\n", "0.5 mm: a poorer casting"},
      {"deviation_1.0", "deviation_mm = 1.0\n", "1.0 mm: a repair blade"},
      {"feed_20", "feed_speed_mm_s = 20\n", "feed 20 mm/s (= default)"},
      {"feed_40", "feed_speed_mm_s = 40\n", "feed 40 mm/s: the deviation's wavelengths pass twice as fast"},
      {"feed_60", "feed_speed_mm_s = 60\n", "feed 60 mm/s"},
      {"cycle_4", "cycle_ms = 4\nt_s_ms = 4\n", "RSI 4 ms (= default)"},
      {"cycle_12", "cycle_ms = 12\nt_s_ms = 12\n", "RSI 12 ms (IPO_FAST off), position loop lag = cycle as in the paper"},
      {"step_+50", "stiffness_step_pct = 50\nstiffness_step_at_mm = 30\n", "contact stiffness +50 % from mid-chord"},
      {"step_-50", "stiffness_step_pct = -50\nstiffness_step_at_mm = 30\n", "contact stiffness -50 % from mid-chord"},
      {"wear", "belt_age_s = 270\n", "a belt 3 wear time constants old (the plateau where it spends 70 % of its life)"},
      {"edge", "edge_ramp_mm = 5\nedge_min_fraction = 0.3\n", "a harsher cut-in: 30 % of the area at the edge, full 5 mm inside"},
      // Blades are ground in several passes: the same blade (deviation, path error, edges) three
      // times; the figures are the third pass's. The only family where `learning` can differ.
      {"passes_3", "passes = 3\n", "the same blade ground three times (the third pass's figures)"},
  };
  return f;
}

std::vector<BenchFamily> select_families(const std::string& list) {
  std::vector<BenchFamily> out;
  std::stringstream in(list);
  for (std::string item; std::getline(in, item, ',');) {
    item = text::trim(item);
    if (item.empty()) continue;
    bool found = false;
    for (const auto& f : bench_families())
      if (f.name == item) {
        out.push_back(f);
        found = true;
      }
    if (!found) {
      std::string names;
      for (const auto& f : bench_families()) names += (names.empty() ? "" : ", ") + f.name;
      throw ScenarioError("unknown family '" + item + "' (" + names + ")");
    }
  }
  if (out.empty()) throw ScenarioError("no family named");
  return out;
}

Scenario family_scenario(const std::string& base_text, const std::string& origin, const std::string& base_dir,
                         const BenchFamily& f) {
  return parse_scenario(base_text + "\n" + f.overrides, origin + " + family " + f.name, base_dir);
}

}  // namespace bf::cellsim
