// The cell simulation: scenario/profile validation, removal calibration, and the default
// scenario's outcomes (the targets that the model meets; docs/cell-simulation.md).
#include <cmath>
#include <string>

#include "host-tools/lib/cell_sim/cell_run.hpp"
#include "host-tools/lib/cell_sim/scenario.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::cellsim;

namespace {
const std::string kScenario = std::string(BF_SOURCE_DIR) + "/host-tools/scenarios/default.scn";

std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "test.scn", "");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_GROUP(CellScenario){};

TEST(CellScenario, DefaultFileParses) {
  const Scenario sc = load_scenario(kScenario);
  CHECK_EQUAL(4, sc.cycle_ms);
  DOUBLES_EQUAL(15.0, sc.f_ref_n, 0);
  CHECK_EQUAL(5u, sc.controllers.size());
}

TEST(CellScenario, RefusalsNameLineAndKey) {
  STRCMP_CONTAINS("test.scn:2: unknown key 'stifness_n_mm'", error_of("profile = p.csv\nstifness_n_mm = 3\n").c_str());
  STRCMP_CONTAINS("test.scn:1: key 'f_ref_n'", error_of("f_ref_n = 15x\nprofile = p.csv\n").c_str());
  STRCMP_CONTAINS("outside [0, 30]", error_of("profile = p.csv\nf_ref_n = 31\n").c_str());
  STRCMP_CONTAINS("4 or 12", error_of("profile = p.csv\ncycle_ms = 8\n").c_str());
  STRCMP_CONTAINS("expected 'key = value'", error_of("profile = p.csv\njust words\n").c_str());
  STRCMP_CONTAINS("missing value", error_of("profile =\n").c_str());
  STRCMP_CONTAINS("no 'profile'", error_of("f_ref_n = 10\n").c_str());
  STRCMP_CONTAINS("unknown controller 'pidx'", error_of("profile = p\ncontrollers = dual, pidx\n").c_str());
}

TEST(CellScenario, ProfileRefusalsNameLine) {
  const std::string path = "/tmp/bf_cell_sim_test_profile.csv";
  {
    FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("s_mm,normal_deg,stiffness_scale\n0,0,1\n1,0,1\n1,0,1\n", f);
    std::fclose(f);
  }
  try {
    BladeProfile::load(path);
    FAIL("a non-increasing s_mm was accepted");
  } catch (const ScenarioError& e) {
    STRCMP_CONTAINS(":4: s_mm must increase", e.what());
  }
}

TEST_GROUP(CellRemoval){};

// A constant 15 N over a whole pass at the reference speeds removes exactly the paper's 0.0362 mm.
TEST(CellRemoval, CalibratedToThePapersExpectedDepth) {
  Scenario sc = load_scenario(kScenario);
  const BladeProfile profile = BladeProfile::load(sc.profile_path);
  ProcessModel pm(sc, profile);
  const double dt = 0.004;
  for (double s = 0; s <= profile.length_mm(); s += sc.feed_speed_mm_s * dt) pm.add_removal_sample(s, 15.0, dt);
  DOUBLES_EQUAL(0.0362, pm.expected_removal_mm(), 1e-12);
  for (const auto& [s, d] : pm.removal_profile(5, profile.length_mm() - 5, 1.0)) DOUBLES_EQUAL(0.0362, d, 0.0362 * 0.01);
}

TEST_GROUP(CellRun){};

TEST(CellRun, DefaultScenarioMeetsTheForceTargets) {
  const Scenario sc = load_scenario(kScenario);
  const BladeProfile profile = BladeProfile::load(sc.profile_path);
  const RunResult dual = run_cell(sc, profile, {"dual", "dual", true});
  const RunResult trad = run_cell(sc, profile, {"traditional", "traditional", true});
  CHECK_TRUE(dual.metrics.completed);
  CHECK_TRUE(trad.metrics.completed);
  CHECK_EQUAL(0, dual.metrics.fault_count);
  // The dual fuzzy PID holds 15 N within +-1.5 N during the pass ...
  CHECK(dual.metrics.band_min >= 13.5 && dual.metrics.band_max <= 16.5);
  // ... with a clearly smaller error than the tuned fixed-gain PID.
  CHECK(dual.metrics.rms_error < 0.9 * trad.metrics.rms_error);
  CHECK((dual.metrics.band_max - dual.metrics.band_min) < (trad.metrics.band_max - trad.metrics.band_min));
  // Removal depth follows the force: within 5 % of the expected depth (the model's residual bias
  // alone is ~3 %, docs/cell-simulation.md).
  CHECK(dual.metrics.removal_mean_error_pct < 5.0);
}

TEST(CellRun, SameSeedSameTrace) {
  const Scenario sc = load_scenario(kScenario);
  const BladeProfile profile = BladeProfile::load(sc.profile_path);
  const RunResult a = run_cell(sc, profile, {"dual", "dual", true});
  const RunResult b = run_cell(sc, profile, {"dual", "dual", true});
  CHECK_EQUAL(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) DOUBLES_EQUAL(a.trace[i].f_meas, b.trace[i].f_meas, 0.0);
}
