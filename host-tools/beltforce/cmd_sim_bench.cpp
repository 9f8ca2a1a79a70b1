// `beltforce sim bench`: "a benchmark that cannot flatter us" (issue 13, docs/bench.md). Every
// family of cell conditions on test seeds the PIDs were not tuned on, against the product's
// controllers and PIDs the tool grid-tunes itself; failed runs are counted, not averaged in.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "host-tools/beltforce/sim_dispatch.hpp"
#include "host-tools/lib/cell_sim/bench.hpp"

namespace {

using namespace bf::cellsim;

const char* kUsage =
    "usage: beltforce sim bench [--families LIST] [--seeds N] [--train-seeds N] [--first-test-seed S]\n"
    "                           [--jobs J] [--out DIR] [--short] [--base FILE]\n"
    "Runs each family (a few overrides of the base scenario, host-tools/scenarios/realistic.scn) on N test\n"
    "seeds against: default (the product as shipped: dual fuzzy PID + speed gain), dual and fc1 (the fuzzy\n"
    "controllers without the speed gain loop), pid_tuned (a fixed PID grid-tuned on the training seeds of\n"
    "the default family, one for all families) and pid_tuned_family (tuned on that family's training seeds).\n"
    "Prints a Markdown table; a failed run (pass not completed, fault latched) is counted, never averaged.\n"
    "  --families L       comma list (default: all; see docs/bench.md)\n"
    "  --seeds N          test seeds S..S+N-1 (default 20)\n"
    "  --first-test-seed S  (default 101; must not overlap the training seeds)\n"
    "  --train-seeds N    training seeds 1..N for the tuning (default 10)\n"
    "  --jobs J           threads (default: the machine's hardware concurrency)\n"
    "  --out DIR          writes DIR/bench.csv, DIR/bench.md, DIR/bench-rms.svg (default out/bench)\n"
    "  --short            default,stiffness_30,feed_60,cycle_12,edge,passes_3 on 5 test and 3 training seeds\n"
    "  --base FILE        the base scenario (default host-tools/scenarios/realistic.scn)\n"
    "Exit code 0 when the bench ran (failed runs are results: the table counts them), 2 on a usage error.\n";

long to_long(const std::string& a, const std::string& v, long lo, long hi) {
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || n < lo || n > hi)
    throw ScenarioError(a + " '" + v + "': expected " + std::to_string(lo) + ".." + std::to_string(hi));
  return n;
}

int run_sim_bench(const bf::cli::Args& args) {
  BenchPlan plan;
  plan.base_path = std::string(BF_SOURCE_DIR) + "/host-tools/scenarios/realistic.scn";
  std::string out = "out/bench", families;
  long seeds = 20, train = 10, first_test = 101, jobs = std::max(1u, std::thread::hardware_concurrency());
  bool short_run = false, seeds_set = false, train_set = false;
  try {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a == "--help" || a == "-h") {
        std::printf("%s", kUsage);
        return 0;
      }
      if (a == "--short") {
        short_run = true;
        continue;
      }
      if (i + 1 >= args.size()) throw ScenarioError("'" + a + "' needs a value or is unknown");
      const std::string v = args[++i];
      if (a == "--families") families = v;
      else if (a == "--out") out = v;
      else if (a == "--base") plan.base_path = v;
      else if (a == "--seeds") seeds = to_long(a, v, 1, 1000), seeds_set = true;
      else if (a == "--train-seeds") train = to_long(a, v, 1, 1000), train_set = true;
      else if (a == "--first-test-seed") first_test = to_long(a, v, 1, 1000000);
      else if (a == "--jobs") jobs = to_long(a, v, 1, 256);
      else throw ScenarioError("unknown argument '" + a + "'");
    }
    // --short: the families that decided the full bench's ranking, few seeds (the README's job).
    if (short_run && families.empty()) families = "default,stiffness_30,feed_60,cycle_12,edge,passes_3";
    if (short_run && !seeds_set) seeds = 5;
    if (short_run && !train_set) train = 3;
    plan.families = families.empty() ? bench_families() : select_families(families);
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "beltforce sim bench: %s\n%s", e.what(), kUsage);
    return 2;
  }
  for (long s = first_test; s < first_test + seeds; ++s) plan.test_seeds.push_back(static_cast<std::uint64_t>(s));
  for (long s = 1; s <= train; ++s) plan.train_seeds.push_back(static_cast<std::uint64_t>(s));
  plan.jobs = static_cast<unsigned>(jobs);
  const auto t0 = std::chrono::steady_clock::now();
  plan.log = [&](const std::string& line) {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "[%6.1f s] %s\n", t, line.c_str());
  };
  BenchResult r;
  try {
    r = run_bench(plan);
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "beltforce sim bench: %s\n", e.what());
    return 2;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  char tail[160];
  std::snprintf(tail, sizeof tail, "\n%d lockstep runs on %ld threads in %.1f s wall.\n", r.runs, jobs, wall);
  const std::string md = bench_markdown(plan, r) + tail;
  std::printf("%s", md.c_str());
  std::filesystem::create_directories(out);
  std::ofstream(out + "/bench.csv") << bench_csv(r);
  std::ofstream(out + "/bench.md") << md;
  const bool plotted = bench_plot(r, out);
  std::printf("\nwritten to %s/: bench.csv, bench.md%s\n", out.c_str(), plotted ? ", bench-rms.svg" : "");
  return 0;
}

const bf::cli::SimRegistration reg{"bench", "every family of cell conditions vs tuned PIDs on unseen seeds (docs/bench.md)",
                                   &run_sim_bench};

}  // namespace
