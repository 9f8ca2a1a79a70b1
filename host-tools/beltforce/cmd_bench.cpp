// `beltforce bench controller --steps N [--inputs worst|typical]`: N full controller steps (speed gain
// limit + FC1 + FC2 + PID update) on inputs prepared before the timed loop (no plant, no I/O inside
// it); prints ns per step. scripts/callgrind-step.sh runs this under callgrind with two N and
// divides the difference in instructions by the difference in N: the exact cost of one step.
//   worst:   |e| >= delta_on every cycle, so FC2 runs every step (the longest path)
//   typical: |e| mostly inside FC1's domain, FC2 off most of the time
#include <time.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "firmware/control/defaults.hpp"
#include "host-tools/beltforce/command.hpp"

namespace {

using bf::fx::q16;

struct Input {
  q16 f_ref, f_meas;
};

// 1024 prepared cycles (a fixed size, so the set-up cost does not depend on N).
std::vector<Input> prepare(bool worst, const bf::control::FuzzyPidConfig& cfg) {
  std::vector<Input> in(1024);
  std::uint32_t x = 2024;
  for (auto& c : in) {
    x = x * 1664525u + 1013904223u;
    const double r = (x >> 8) / 16777216.0;  // [0, 1)
    c.f_ref = q16::from_int(20);
    double e;
    if (worst) e = (r < 0.5 ? -1 : 1) * (cfg.delta_on.to_double() + 14 * (r < 0.5 ? 2 * r : 2 * r - 1));
    else e = (r - 0.5) * 8;  // +-4 N
    c.f_meas = c.f_ref - q16::from_double(e);
  }
  return in;
}

int bench_controller(const bf::cli::Args& args) {
  long steps = 1000000;
  bool worst = true;
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (args[i] == "--steps" && i + 1 < args.size()) steps = std::stol(args[++i]);
    else if (args[i] == "--inputs" && i + 1 < args.size()) {
      const std::string v = args[++i];
      if (v != "worst" && v != "typical") throw std::invalid_argument("--inputs worst|typical");
      worst = v == "worst";
    } else throw std::invalid_argument("unknown argument '" + args[i] + "' (see --help)");
  }
  if (steps <= 0) throw std::invalid_argument("--steps must be > 0");
  const auto cfg = bf::control::default_fuzzy_pid_config();
  const auto sg = bf::control::default_speed_gain_config();
  const std::vector<Input> in = prepare(worst, cfg);
  bf::control::FuzzyPidState st{};
  std::int64_t sum = 0;
  long fc2 = 0;
  timespec c0{}, c1{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) {
    const Input& c = in[static_cast<std::size_t>(k) & 1023u];
    const q16 lim = bf::control::correction_limit(sg, c.f_ref - c.f_meas);
    const auto o = bf::control::update(cfg, st, c.f_ref, c.f_meas, lim);
    sum += o.u.raw();
    fc2 += o.fc2_on;
  }
  const auto t1 = std::chrono::steady_clock::now();
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
  const double ns = std::chrono::duration<double, std::nano>(t1 - t0).count();
  const double cpu_ns = (static_cast<double>(c1.tv_sec - c0.tv_sec) * 1e9 + static_cast<double>(c1.tv_nsec - c0.tv_nsec));
  const double n = static_cast<double>(steps);
  // CPU time is the figure to quote on a shared machine; wall time includes other processes' slices.
  std::printf("controller step (speed gain + FC1 + FC2 + PID), inputs %s: %ld steps, %.1f ns/step CPU, %.1f ns/step wall, "
              "FC2 on %.0f %%, checksum %lld\n",
              worst ? "worst" : "typical", steps, cpu_ns / n, ns / n, 100.0 * static_cast<double>(fc2) / n, static_cast<long long>(sum));
  return 0;
}

int run_bench(const bf::cli::Args& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::printf(
        "usage: beltforce bench controller [--steps N] [--inputs worst|typical]\n"
        "Runs N full controller steps (speed gain limit, FC1, FC2, PID) on prepared inputs and prints ns/step.\n"
        "For exact instruction counts use scripts/callgrind-step.sh.\n");
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "controller") return bench_controller(args);
  throw std::invalid_argument("unknown benchmark '" + args[0] + "' (see --help)");
}

const bf::cli::Registration reg{"bench", "micro-benchmarks: controller step time", &run_bench};

}  // namespace
