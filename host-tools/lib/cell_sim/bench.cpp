#include "host-tools/lib/cell_sim/bench.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "host-tools/lib/cell_sim/parallel_for.hpp"
#include "host-tools/lib/cell_sim/run_tally.hpp"
#include "host-tools/lib/plot/gnuplot.hpp"

namespace bf::cellsim {

namespace {

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw ScenarioError(path + ": cannot open scenario file");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string fmt(double v, int decimals) {
  if (!std::isfinite(v)) return "nan";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

// A bench controller as a scenario + choice: the product's default configuration (dual fuzzy PID
// with the speed gain loop), the fuzzy controllers without the speed gain loop (with it both
// equal `default`: docs/cell-simulation.md), and the tuned PIDs (speed gain on, like `traditional`).
struct Contender {
  Scenario sc;
  ControllerChoice choice;
  bool runnable = true;  // false: the tuner rejected every gain (all runs count as failed)
};

Contender contender(const Scenario& sc, const std::string& name, const PidTuning& all, const PidTuning& family) {
  if (name == "default") return {sc, {"dual", "default", true}};
  if (name == "learning") {
    Scenario on = sc;
    on.pass_learning = "on";
    return {on, {"dual", "learning", true}};
  }
  if (name == "dual") return {sc, {"dual", "dual", false}};
  if (name == "fc1") return {sc, {"fc1", "fc1", false}};
  const PidTuning& t = name == "pid_tuned" ? all : family;
  return {with_pid(sc, t.kp, t.ki, t.kd), {"pid", name, true}, t.found};
}

}  // namespace

BenchResult run_bench(const BenchPlan& plan) {
  const std::set<std::uint64_t> train(plan.train_seeds.begin(), plan.train_seeds.end());
  for (const std::uint64_t s : plan.test_seeds)
    if (train.count(s)) throw ScenarioError("test seed " + std::to_string(s) + " is also a training seed: a bench tests on seeds it did not tune on");
  const auto log = [&](const std::string& line) {
    if (plan.log) plan.log(line);
  };
  const std::string text = read_text(plan.base_path);
  const auto slash = plan.base_path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : plan.base_path.substr(0, slash);
  const Scenario base = family_scenario(text, plan.base_path, dir, bench_families().front());
  const BladeProfile profile = BladeProfile::load(base.profile_path);  // families keep the profile

  // Distinct scenarios: a family equal to an earlier one (or to default) is tuned and run once.
  std::vector<Scenario> scenarios{base};  // [0]: the default family (pid_tuned's)
  std::vector<std::size_t> of_family;
  for (const auto& f : plan.families) {
    const Scenario sc = family_scenario(text, plan.base_path, dir, f);
    std::size_t u = 0;
    while (u < scenarios.size() && !(scenarios[u] == sc)) ++u;
    if (u == scenarios.size()) scenarios.push_back(sc);
    of_family.push_back(u);
  }
  std::set<std::size_t> used(of_family.begin(), of_family.end());

  BenchResult r;
  const auto tune = [&](std::size_t u, const std::string& what) {
    PidTuning t = tune_pid(scenarios[u], profile, plan.train_seeds, plan.grid, plan.jobs);
    r.runs += t.runs;
    char b[256];
    if (t.found)
      std::snprintf(b, sizeof b, "tuned %s: %s (mean RMS %.3f N on %zu training seeds; %d points, %d rejected)", what.c_str(),
                    pid_label(t.kp, t.ki, t.kd).c_str(), t.train_rms_n, plan.train_seeds.size(), t.points, t.rejected);
    else
      std::snprintf(b, sizeof b, "tuned %s: every gain rejected (%d points)", what.c_str(), t.points);
    log(b);
    return t;
  };
  std::vector<PidTuning> tuned(scenarios.size());
  tuned[0] = tune(0, "pid_tuned (default family)");
  r.tuned = tuned[0];
  for (std::size_t u = 1; u < scenarios.size(); ++u) {
    std::string names;
    for (std::size_t i = 0; i < plan.families.size(); ++i)
      if (of_family[i] == u) names += (names.empty() ? "" : ", ") + plan.families[i].name;
    tuned[u] = tune(u, "pid_tuned_family (" + names + ")");
  }
  for (std::size_t i = 0; i < plan.families.size(); ++i) r.family_tuned.push_back(tuned[of_family[i]]);

  // The test runs: every used scenario x controller x test seed, in parallel.
  struct Job {
    std::size_t u, c;
    std::uint64_t seed;
  };
  std::vector<Job> jobs;
  for (const std::size_t u : used)
    for (std::size_t c = 0; c < kBenchControllers.size(); ++c)
      for (const std::uint64_t s : plan.test_seeds) jobs.push_back({u, c, s});
  log("testing: " + std::to_string(jobs.size()) + " runs (" + std::to_string(used.size()) + " distinct scenarios x " +
      std::to_string(kBenchControllers.size()) + " controllers x " + std::to_string(plan.test_seeds.size()) + " test seeds)");
  std::vector<RunMetrics> metrics(jobs.size());
  std::vector<char> ran(jobs.size(), 0);
  parallel_for(jobs.size(), plan.jobs, [&](std::size_t i) {
    Contender k = contender(scenarios[jobs[i].u], kBenchControllers[jobs[i].c], tuned[0], tuned[jobs[i].u]);
    if (!k.runnable) return;
    k.sc.seed = jobs[i].seed;
    metrics[i] = run_cell(k.sc, profile, k.choice).metrics;
    ran[i] = 1;
  });
  r.runs += static_cast<int>(jobs.size());

  for (std::size_t i = 0; i < plan.families.size(); ++i)
    for (std::size_t c = 0; c < kBenchControllers.size(); ++c) {
      BenchRow row;
      row.family = plan.families[i].name;
      row.controller = kBenchControllers[c];
      Tally ok;
      for (std::size_t j = 0; j < jobs.size(); ++j) {
        if (jobs[j].u != of_family[i] || jobs[j].c != c) continue;
        ++row.runs;
        if (!ran[j] || Tally::run_failed(metrics[j])) ++row.failed;
        else ok.add(metrics[j], scenarios[jobs[j].u].f_ref_n);
      }
      const double nan = std::numeric_limits<double>::quiet_NaN();
      const bool any = ok.runs > 0;
      row.rms_mean_n = any ? ok.rms_sum / ok.runs : nan;
      row.rms_worst_n = any ? ok.rms_worst : nan;
      row.max_abs_err_worst_n = any ? ok.max_err_worst : nan;
      row.true_band_lo_n = any ? ok.true_min : nan;
      row.true_band_hi_n = any ? ok.true_max : nan;
      row.removal_mad_pct = any ? ok.removal_mad_sum / ok.runs : nan;
      r.rows.push_back(row);
    }
  return r;
}

std::string bench_csv(const BenchResult& r) {
  std::ostringstream o;
  o << "family,controller,rms_mean_n,rms_worst_n,max_abs_err_worst_n,true_band_lo_n,true_band_hi_n,removal_mad_pct,failed_runs\n";
  for (const auto& w : r.rows)
    o << w.family << "," << w.controller << "," << fmt(w.rms_mean_n, 4) << "," << fmt(w.rms_worst_n, 4) << ","
      << fmt(w.max_abs_err_worst_n, 4) << "," << fmt(w.true_band_lo_n, 3) << "," << fmt(w.true_band_hi_n, 3) << ","
      << fmt(w.removal_mad_pct, 3) << "," << w.failed << "\n";
  return o.str();
}

std::string bench_markdown(const BenchPlan& plan, const BenchResult& r) {
  std::ostringstream o;
  const auto seeds = [](const std::vector<std::uint64_t>& v) {
    if (v.empty()) return std::string("none");
    return std::to_string(v.size()) + " (" + std::to_string(v.front()) + ".." + std::to_string(v.back()) + ")";
  };
  o << "# Controller bench\n\nBase " << plan.base_path.substr(plan.base_path.find_last_of('/') + 1) << ", "
    << plan.families.size() << " families, test seeds " << seeds(plan.test_seeds) << ", training seeds "
    << seeds(plan.train_seeds) << " (docs/bench.md).\n\n"
    << "- pid_tuned (one PID for every family, tuned on default's training seeds): "
    << (r.tuned.found ? pid_label(r.tuned.kp, r.tuned.ki, r.tuned.kd) : std::string("every gain rejected")) << "\n";
  for (std::size_t i = 0; i < plan.families.size(); ++i) {
    const PidTuning& t = r.family_tuned[i];
    o << "- pid_tuned_family " << plan.families[i].name << ": "
      << (t.found ? pid_label(t.kp, t.ki, t.kd) : std::string("every gain rejected")) << "\n";
  }
  o << "\n| family | controller | RMS err N mean | RMS err N worst | max abs err N worst | true force band N | "
       "removal MAD % | failed runs |\n|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < r.rows.size(); i += kBenchControllers.size()) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < kBenchControllers.size(); ++c)
      if (r.rows[i + c].failed == 0) best = std::min(best, r.rows[i + c].rms_mean_n);
    for (std::size_t c = 0; c < kBenchControllers.size(); ++c) {
      const BenchRow& w = r.rows[i + c];
      const bool bold = w.failed == 0 && w.rms_mean_n == best;
      o << "| " << w.family << " | " << w.controller << " | " << (bold ? "**" : "") << fmt(w.rms_mean_n, 3)
        << (bold ? "**" : "") << " | " << fmt(w.rms_worst_n, 3) << " | " << fmt(w.max_abs_err_worst_n, 2) << " | "
        << fmt(w.true_band_lo_n, 2) << "-" << fmt(w.true_band_hi_n, 2) << " | " << fmt(w.removal_mad_pct, 2) << " | "
        << w.failed << "/" << w.runs << " |\n";
    }
  }
  o << "\nBold: the smallest mean RMS error of the family among controllers with no failed run. "
       "Figures are over the runs that did not fail.\n";
  return o.str();
}

bool bench_plot(const BenchResult& r, const std::string& dir) {
  const std::string csv = dir + "/bench-rms.csv";
  {
    std::ofstream f(csv);
    f << "family";
    for (const auto& c : kBenchControllers) f << "," << c;
    f << "\n";
    for (std::size_t i = 0; i < r.rows.size(); i += kBenchControllers.size()) {
      f << r.rows[i].family;
      // A row with a failed run has no bar: its mean over the runs left would stand beside
      // controllers that completed every pass (as in the table's bold rule).
      for (std::size_t c = 0; c < kBenchControllers.size(); ++c) {
        const BenchRow& w = r.rows[i + c];
        f << "," << fmt(w.failed == 0 ? w.rms_mean_n : std::numeric_limits<double>::quiet_NaN(), 4);
      }
      f << "\n";
    }
  }
  plot::Figure fig;
  fig.png = dir + "/bench-rms.svg";
  fig.title = "Mean RMS force error per family and controller (test seeds; no bar: a run failed, bench.csv counts them)";
  fig.xlabel = "family";
  fig.ylabel = "RMS error of the measured force during the feed, N";
  fig.extra = {"set termoption noenhanced",  // family and controller names have underscores
               "set style data histograms", "set style histogram clustered gap 1", "set style fill solid 0.85 border -1",
               "set xtics rotate by -35", "set yrange [0:*]", "set key inside left top"};
  for (std::size_t c = 0; c < kBenchControllers.size(); ++c)
    fig.series.push_back({csv, 1, static_cast<int>(c) + 2, kBenchControllers[c], "histograms", true});
  return plot::render(fig);
}

}  // namespace bf::cellsim
