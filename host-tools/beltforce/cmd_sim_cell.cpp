// `beltforce sim cell`: the whole grinding cell on a desk (docs/cell-simulation.md).
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "host-tools/beltforce/sim_dispatch.hpp"
#include "host-tools/lib/cell_sim/cell_run.hpp"
#include "host-tools/lib/cell_sim/report.hpp"

namespace {

const char* kUsage =
    "usage: beltforce sim cell [--scenario FILE] [--out DIR] [--controllers LIST] [--speed-gain on|off|both]\n"
    "                          [--seed N] [--model firmware|direct] [--quiet]\n"
    "Runs the firmware's cell loop (state machine, supervisor, dual fuzzy PID, speed gain loop,\n"
    "gravity compensation) in lockstep with a robot, sensor and grinding-process model: approach,\n"
    "first contact, a grinding pass along a blade profile, retract. Every controller of the scenario\n"
    "runs the same scenario with the same seed.\n"
    "  --scenario FILE   scenario file (default: host-tools/scenarios/default.scn of the source tree)\n"
    "  --out DIR         where traces, plots and summary.md go (default: out/cell)\n"
    "  --controllers L   comma list of dual, fc1, traditional, pid_a, pid_b (overrides the scenario)\n"
    "  --speed-gain X    on, off or both (overrides the scenario)\n"
    "  --model M         firmware (default): app::Cell, ATI driver on virtual CAN vs the NETCANOEM\n"
    "                    emulator, RSI link vs the KUKA emulator; direct: the cell loop called directly\n";

void progress(std::size_t done, std::size_t total, const std::string& what) {
  const int width = 30;
  const int filled = static_cast<int>(static_cast<double>(done) / static_cast<double>(total) * width);
  std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu %-40s", filled, "##############################", width - filled, "", done,
               total, what.c_str());
  if (done == total) std::fprintf(stderr, "\n");
}

int run_sim_cell(const bf::cli::Args& args) {
  std::string scenario_path = std::string(BF_SOURCE_DIR) + "/host-tools/scenarios/default.scn";
  std::string out = "out/cell", controllers, speed_gain, seed, model;
  bool quiet = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + a);
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::printf("%s", kUsage);
      return 0;
    } else if (a == "--scenario") scenario_path = next();
    else if (a == "--out") out = next();
    else if (a == "--controllers") controllers = next();
    else if (a == "--speed-gain") speed_gain = next();
    else if (a == "--seed") seed = next();
    else if (a == "--model") model = next();
    else if (a == "--quiet") quiet = true;
    else {
      std::fprintf(stderr, "beltforce sim cell: unknown argument '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  bf::cellsim::Scenario sc;
  bf::cellsim::BladeProfile profile;
  try {
    std::string overrides;
    if (!controllers.empty()) overrides += "controllers = " + controllers + "\n";
    if (!speed_gain.empty()) overrides += "speed_gain = " + speed_gain + "\n";
    if (!seed.empty()) overrides += "seed = " + seed + "\n";
    if (!model.empty()) overrides += "model = " + model + "\n";
    sc = bf::cellsim::load_scenario(scenario_path);
    if (!overrides.empty()) {
      // Command-line overrides go through the same parser, so they are checked the same way.
      auto o = bf::cellsim::parse_scenario("profile = " + sc.profile_path + "\n" + overrides, "command line", "");
      if (!controllers.empty()) sc.controllers = o.controllers;
      if (!speed_gain.empty()) sc.speed_gain = o.speed_gain;
      if (!seed.empty()) sc.seed = o.seed;
      if (!model.empty()) sc.model = o.model;
    }
    profile = bf::cellsim::BladeProfile::load(sc.profile_path);
  } catch (const bf::cellsim::ScenarioError& e) {
    std::fprintf(stderr, "beltforce sim cell: %s\n", e.what());
    return 2;
  }
  std::filesystem::create_directories(out);
  const auto choices = bf::cellsim::controllers_of(sc);
  std::vector<bf::cellsim::RunResult> runs;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (!quiet) progress(i, choices.size(), choices[i].label);
    runs.push_back(bf::cellsim::run_cell(sc, profile, choices[i]));
  }
  if (!quiet) progress(choices.size(), choices.size(), "done");
  const std::string summary = bf::cellsim::write_report(sc, runs, out);
  std::printf("%s\nwritten to %s/: summary.md, force-pass.png, gains.png, removal-depth.png, trace-*.csv\n",
              summary.c_str(), out.c_str());
  return 0;
}

const bf::cli::SimRegistration reg{"cell", "the whole grinding cell: firmware + robot, sensor and process models",
                                   &run_sim_cell};

}  // namespace
