// `beltforce sim bench` (docs/bench.md): the families change the scenario they say they change
// and nothing else; the tuning sees the training seeds only (its result does not move when the
// test seeds do, and a seed in both sets is refused); bench.csv has its header and exactly one row
// per family and controller; the outcome does not depend on the number of threads. A tiny grid
// keeps the runs few: the protocol, not the grid, is under test.
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>

#include "host-tools/lib/cell_sim/bench.hpp"
#include "tests/host/run_command.hpp"

#include <CppUTest/TestHarness.h>
#include <CppUTest/MemoryLeakWarningPlugin.h>

using namespace bf::cellsim;

namespace {
const std::string kBase = std::string(BF_SOURCE_DIR) + "/host-tools/scenarios/realistic.scn";

std::string base_text() {
  std::ifstream f(kBase);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

BenchPlan tiny_plan(const std::vector<std::uint64_t>& test_seeds) {
  BenchPlan p;
  p.base_path = kBase;
  p.families = select_families("default,stiffness_15,feed_60");
  p.test_seeds = test_seeds;
  p.train_seeds = {1, 2};
  p.grid = {{0.1, 0.2}, {0.48}, {0.2}, false};
  p.jobs = 1;
  return p;
}

// CppUTest's leak detector is paused around a bench: its operator new is not thread-safe, and it
// counts the tables built once on first use (the family list, the controllers' labels, the
// parameter table of the firmware model's PLC) as leaks of whichever test touches them first.
struct PauseLeakDetection {
  PauseLeakDetection() { MemoryLeakWarningPlugin::saveAndDisableNewDeleteOverloads(); }
  ~PauseLeakDetection() { MemoryLeakWarningPlugin::restoreNewDeleteOverloads(); }
};
}  // namespace

TEST_GROUP(SimBench){};

TEST(SimBench, EachFamilyChangesWhatItSaysAndNothingElse) {
  const std::string text = base_text();
  const std::string dir = std::string(BF_SOURCE_DIR) + "/host-tools/scenarios";
  const Scenario base = load_scenario(kBase);
  const std::map<std::string, std::function<void(Scenario&)>> expect{
      {"default", [](Scenario&) {}},
      {"stiffness_5", [](Scenario& s) { s.stiffness_n_mm = 5; s.configured_stiffness_n_mm = 15; s.max_total_correction_mm = 10; }},
      {"stiffness_15", [](Scenario& s) { s.stiffness_n_mm = 15; }},
      {"stiffness_30", [](Scenario& s) { s.stiffness_n_mm = 30; s.configured_stiffness_n_mm = 15; }},
      {"stiffness_60", [](Scenario& s) { s.stiffness_n_mm = 60; s.configured_stiffness_n_mm = 15; }},
      {"deviation_0.2", [](Scenario& s) { s.deviation_mm = 0.2; }},
      {"deviation_0.5", [](Scenario& s) { s.deviation_mm = 0.5; }},
      {"deviation_1.0", [](Scenario& s) { s.deviation_mm = 1.0; }},
      {"feed_20", [](Scenario& s) { s.feed_speed_mm_s = 20; }},
      {"feed_40", [](Scenario& s) { s.feed_speed_mm_s = 40; }},
      {"feed_60", [](Scenario& s) { s.feed_speed_mm_s = 60; }},
      {"cycle_4", [](Scenario& s) { s.cycle_ms = 4; s.t_s_ms = 4; }},
      {"cycle_12", [](Scenario& s) { s.cycle_ms = 12; s.t_s_ms = 12; }},
      {"step_+50", [](Scenario& s) { s.stiffness_step_pct = 50; s.stiffness_step_at_mm = 30; }},
      {"step_-50", [](Scenario& s) { s.stiffness_step_pct = -50; s.stiffness_step_at_mm = 30; }},
      {"wear", [](Scenario& s) { s.belt_age_s = 270; }},
      {"edge", [](Scenario& s) { s.edge_ramp_mm = 5; s.edge_min_fraction = 0.3; }},
      {"passes_3", [](Scenario& s) { s.passes = 3; }},
  };
  CHECK_EQUAL(expect.size(), bench_families().size());
  int differ = 0;
  for (const auto& f : bench_families()) {
    Scenario want = base;
    expect.at(f.name)(want);
    const Scenario got = family_scenario(text, kBase, dir, f);
    CHECK_TEXT(got == want, f.name.c_str());
    if (!(got == base)) ++differ;
  }
  CHECK_EQUAL(13, differ);  // the four that repeat the base's value (stiffness_15, ...) and default do not
  // The base is realistic.scn: its realism is on in every family.
  STRCMP_EQUAL("on", base.fluctuation_at_sensor.c_str());
  DOUBLES_EQUAL(1.5, base.contact_exponent, 0);
}

TEST(SimBench, UnknownFamilyIsRefused) {
  CHECK_THROWS(ScenarioError, select_families("default,stiffness_7"));
}

TEST(SimBench, TuningSeesOnlyTheTrainingSeeds) {
  PauseLeakDetection pause;
  const BenchResult a = run_bench(tiny_plan({101}));
  const BenchResult b = run_bench(tiny_plan({150}));
  CHECK_TRUE(a.tuned.found);
  DOUBLES_EQUAL(a.tuned.kp, b.tuned.kp, 0);
  DOUBLES_EQUAL(a.tuned.train_rms_n, b.tuned.train_rms_n, 0);
  DOUBLES_EQUAL(a.family_tuned[2].kp, b.family_tuned[2].kp, 0);
  DOUBLES_EQUAL(a.family_tuned[2].train_rms_n, b.family_tuned[2].train_rms_n, 0);
  // ... and it is the tuner's answer on those seeds alone.
  const BenchPlan p = tiny_plan({101});
  const Scenario base = load_scenario(kBase);
  const PidTuning direct = tune_pid(base, BladeProfile::load(base.profile_path), p.train_seeds, p.grid, 1);
  DOUBLES_EQUAL(direct.kp, a.tuned.kp, 0);
  DOUBLES_EQUAL(direct.train_rms_n, a.tuned.train_rms_n, 0);
  // The test rows did move with the test seeds (they are other draws).
  CHECK_TRUE(a.rows[0].rms_mean_n != b.rows[0].rms_mean_n);
  CHECK_THROWS(ScenarioError, run_bench(tiny_plan({2})));  // a training seed as test seed
}

TEST(SimBench, CsvHasOneRowPerFamilyAndControllerAndThreadsDoNotMatter) {
  PauseLeakDetection pause;
  BenchPlan p = tiny_plan({101});
  const std::string csv = bench_csv(run_bench(p));
  p.jobs = 2;
  STRCMP_EQUAL(csv.c_str(), bench_csv(run_bench(p)).c_str());
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  STRCMP_EQUAL("family,controller,rms_mean_n,rms_worst_n,max_abs_err_worst_n,true_band_lo_n,true_band_hi_n,removal_mad_pct,failed_runs",
               line.c_str());
  std::map<std::string, std::string> rows;  // "family,controller" -> the figures
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto second = line.find(',', line.find(',') + 1);
    CHECK_TRUE(rows.emplace(line.substr(0, second), line.substr(second)).second);  // no duplicate
  }
  CHECK_EQUAL(3 * static_cast<int>(kBenchControllers.size()), n);
  for (const auto& c : kBenchControllers) {
    CHECK_TRUE(rows.count("feed_60," + c));
    // stiffness_15 is the base's stiffness: the same scenario, run once, the same figures
    STRCMP_EQUAL(rows.at("default," + c).c_str(), rows.at("stiffness_15," + c).c_str());
  }
  CHECK_TRUE(rows.at("default,default") != rows.at("feed_60,default"));
  // One pass: the learned feedforward only learns, `learning` is `default`.
  STRCMP_EQUAL(rows.at("default,default").c_str(), rows.at("default,learning").c_str());
}

TEST(SimBench, CliUsage) {
  const auto help = bf::testing::run_tool("beltforce sim bench --help");
  CHECK_EQUAL(0, help.status);
  STRCMP_CONTAINS("pid_tuned_family", help.output.c_str());
  CHECK_EQUAL(2, bf::testing::run_tool("beltforce sim bench --families nope").status);
  CHECK_EQUAL(2, bf::testing::run_tool("beltforce sim bench --first-test-seed 5").status);  // overlaps 1..10
  CHECK_EQUAL(2, bf::testing::run_tool("beltforce sim bench --seeds 0").status);
  CHECK_EQUAL(2, bf::testing::run_tool("beltforce sim bench --bogus 1").status);
}
