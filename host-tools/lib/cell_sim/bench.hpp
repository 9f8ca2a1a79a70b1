// `beltforce sim bench` (docs/bench.md): every family of bench_families.hpp on test seeds against
// the product's controllers and two fixed PIDs grid-tuned on separate training seeds, one for all
// families (tuned on `default`, as a user tunes once) and one per family. One row per family and
// controller; a run that fails is counted, never averaged in.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "host-tools/lib/cell_sim/bench_families.hpp"
#include "host-tools/lib/cell_sim/pid_tuning.hpp"

namespace bf::cellsim {

struct BenchPlan {
  std::string base_path;                  // the base scenario file (realistic.scn)
  std::vector<BenchFamily> families;
  std::vector<std::uint64_t> test_seeds;  // disjoint from train_seeds (run_bench refuses overlap)
  std::vector<std::uint64_t> train_seeds;
  PidGrid grid = default_pid_grid();
  unsigned jobs = 1;
  std::function<void(const std::string&)> log;  // progress lines (optional)
};

// The bench's controllers, in the table's order.
// `learning`: `default` with the learned feedforward along the pass on (control.pass_learning,
// off in the product's defaults): the same as `default` on one pass, its effect on repeated ones.
inline const std::vector<std::string> kBenchControllers{"default", "learning", "dual", "fc1", "pid_tuned", "pid_tuned_family"};

struct BenchRow {
  std::string family, controller;
  int runs = 0, failed = 0;  // the figures below are over the runs - failed that did not fail
  double rms_mean_n = 0, rms_worst_n = 0, max_abs_err_worst_n = 0;
  double true_band_lo_n = 0, true_band_hi_n = 0;
  double removal_mad_pct = 0;  // mean over those runs of RunMetrics::removal_mad_pct
};

struct BenchResult {
  PidTuning tuned;                    // pid_tuned: on the default family's training seeds
  std::vector<PidTuning> family_tuned;  // pid_tuned_family, per plan family
  std::vector<BenchRow> rows;         // family-major, kBenchControllers order
  int runs = 0;                       // lockstep runs made (tuning + test)
};

// Throws ScenarioError for a bad base file or overlapping seed sets.
BenchResult run_bench(const BenchPlan& plan);

// The CSV of bench.csv (header + one line per row; "nan" where every run failed).
std::string bench_csv(const BenchResult& r);
// bench.md: the plan, the tuned gains, the table (the best RMS of each family in bold).
std::string bench_markdown(const BenchPlan& plan, const BenchResult& r);
// dir/bench-rms.svg (grouped bars: mean RMS per family per controller; none for a row with a
// failed run) and its CSV; false when gnuplot failed (bench.csv has the numbers either way).
bool bench_plot(const BenchResult& r, const std::string& dir);

}  // namespace bf::cellsim
