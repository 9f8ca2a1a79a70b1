#include "host-tools/lib/cell_sim/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "host-tools/lib/plot/gnuplot.hpp"

namespace bf::cellsim {

std::string run_key(const ControllerChoice& c) { return c.key + (c.speed_gain ? "-sg" : ""); }

namespace {

void write_trace(const RunResult& r, const std::string& path) {
  std::ofstream f(path);
  f << "t_s,s_mm,state,f_ref_n,f_meas_n,f_true_n,correction_mm,u_limit_mm,kp,ki,kd,dkp,dki,dkd,lambda_p,lambda_d,fc2_on,fault\n";
  char buf[512];
  for (const auto& c : r.trace) {
    std::snprintf(buf, sizeof buf, "%.4f,%.3f,%d,%.3f,%.4f,%.4f,%.5f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d\n",
                  c.t, c.s_mm, c.state, c.f_ref, c.f_meas, c.f_true, c.correction_mm, c.u_limit_mm, c.kp, c.ki, c.kd,
                  c.dkp, c.dki, c.dkd, c.lambda_p, c.lambda_d, c.fc2_on, c.fault);
    f << buf;
  }
}

void write_removal(const RunResult& r, const std::string& path) {
  std::ofstream f(path);
  f << "s_mm,depth_mm\n";
  for (const auto& [s, d] : r.removal) f << s << "," << d << "\n";
}

// Histogram of removal depth (Fig. 13): one column per run.
void write_histogram(const std::vector<RunResult>& runs, const std::string& path, double lo, double hi, int bins) {
  std::vector<std::vector<double>> counts(runs.size(), std::vector<double>(static_cast<std::size_t>(bins), 0.0));
  for (std::size_t r = 0; r < runs.size(); ++r) {
    for (const auto& [s, d] : runs[r].removal) {
      int b = static_cast<int>((d - lo) / (hi - lo) * bins);
      b = std::clamp(b, 0, bins - 1);
      counts[r][static_cast<std::size_t>(b)] += 1;
    }
    const double n = static_cast<double>(std::max<std::size_t>(1, runs[r].removal.size()));
    for (auto& c : counts[r]) c = c / n * 100.0;
  }
  std::ofstream f(path);
  f << "depth_um";
  for (const auto& r : runs) f << "," << run_key(r.controller);
  f << "\n";
  for (int b = 0; b < bins; ++b) {
    f << (lo + (b + 0.5) * (hi - lo) / bins) * 1000.0;
    for (std::size_t r = 0; r < runs.size(); ++r) f << "," << counts[r][static_cast<std::size_t>(b)];
    f << "\n";
  }
}

const RunResult* find(const std::vector<RunResult>& runs, const std::string& key, bool sg) {
  for (const auto& r : runs)
    if (r.controller.key == key && r.controller.speed_gain == sg) return &r;
  for (const auto& r : runs)
    if (r.controller.key == key) return &r;
  return nullptr;
}

std::string base_name(const std::string& origin) { return origin.substr(origin.find_last_of('/') + 1); }

// The scenario's timed writes and commands as the node answered them (refusals with their abort
// code and meaning), and where the force settled at the end of the feed.
std::string actions_section(const std::vector<RunResult>& runs) {
  std::ostringstream md;
  char line[1024];
  md << "\nScenario writes and commands, sent by the PLC as SDO downloads to the node (each parameter write "
        "after the unlock 0x2000 \"unlk\"; the node is operational):\n\n";
  md << "| controller | t s | line | request | object | answer |\n|---|---|---|---|---|---|\n";
  int refused = 0;
  for (const auto& r : runs)
    for (const auto& a : r.actions) {
      if (!a.accepted) ++refused;
      std::snprintf(line, sizeof line, "| %s | %.3f | %s | %s | %s | %s |\n", r.controller.label.c_str(), a.t_s,
                    base_name(a.origin).c_str(), a.what.c_str(), a.address.c_str(),
                    a.accepted ? "accepted" : ("**refused**: " + a.abort_text).c_str());
      md << line;
    }
  if (refused > 0) {
    md << "\nRefused (" << refused << "):\n\n";
    for (const auto& r : runs)
      for (const auto& a : r.actions)
        if (!a.accepted) {
          // A robot command (RSI, no SDO) has no abort code: its text says why.
          if (a.abort_code == 0)
            std::snprintf(line, sizeof line, "- %s, t = %.3f s, %s: %s refused: %s\n", r.controller.label.c_str(), a.t_s,
                          base_name(a.origin).c_str(), a.what.c_str(), a.abort_text.c_str());
          else
            std::snprintf(line, sizeof line, "- %s, t = %.3f s, %s: %s refused, abort 0x%08X: %s\n", r.controller.label.c_str(), a.t_s,
                          base_name(a.origin).c_str(), a.what.c_str(), a.abort_code, a.abort_text.c_str());
          md << line;
        }
  } else {
    md << "\nRefused: none.\n";
  }
  md << "\nWhere the force settled: the feed's last second in FORCE.\n\n";
  md << "| controller | window s | mean measured force N | reference N | mean - reference N |\n|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    const auto& m = r.metrics;
    std::snprintf(line, sizeof line, "| %s | %.3f | %.3f | %.3f | %+.3f |\n", r.controller.label.c_str(), m.last_second_window_s,
                  m.last_second_mean_n, m.last_second_ref_n, m.last_second_mean_n - m.last_second_ref_n);
    md << line;
  }
  return md.str();
}

}  // namespace

std::string write_report(const Scenario& sc, const std::vector<RunResult>& runs, const std::string& dir) {
  for (const auto& r : runs) {
    write_trace(r, dir + "/trace-" + run_key(r.controller) + ".csv");
    write_removal(r, dir + "/removal-" + run_key(r.controller) + ".csv");
  }
  const double exp_mm = runs.empty() ? 0.0 : runs[0].metrics.removal_expected_mm;
  write_histogram(runs, dir + "/removal-histogram.csv", exp_mm * 0.7, exp_mm * 1.3, 24);

  // --- plots ---
  const RunResult* dual = find(runs, "dual", true);
  const RunResult* trad = find(runs, "traditional", true);
  if (!trad) trad = find(runs, "pid_a", true);
  std::vector<std::string> pngs;
  {
    plot::Figure fig;
    fig.png = dir + "/force-pass.png";
    fig.title = "Contact force during the pass at F_{ref} = " + std::to_string(static_cast<int>(sc.f_ref_n)) +
                " N (paper Fig. 10): measured, compensated";
    fig.xlabel = "time (s)";
    fig.ylabel = "normal force (N)";
    char band[160];
    std::snprintf(band, sizeof band, "set arrow from graph 0, first %.2f to graph 1, first %.2f nohead dt 2 lc rgb 'gray'",
                  sc.f_ref_n + 1.5, sc.f_ref_n + 1.5);
    fig.extra.push_back(band);
    std::snprintf(band, sizeof band, "set arrow from graph 0, first %.2f to graph 1, first %.2f nohead dt 2 lc rgb 'gray'",
                  sc.f_ref_n - 1.5, sc.f_ref_n - 1.5);
    fig.extra.push_back(band);
    double f_hi = sc.f_ref_n;  // a scenario write may raise the reference
    for (const auto& r : runs)
      for (const auto& c : r.trace) f_hi = std::max(f_hi, c.f_ref);
    std::snprintf(band, sizeof band, "set yrange [0:%.1f]", f_hi + 5.0);
    fig.extra.push_back(band);
    for (const RunResult* r : {trad, dual})
      if (r) fig.series.push_back({dir + "/trace-" + run_key(r->controller) + ".csv", 1, 5, r->controller.label, "lines lw 1.5"});
    if (plot::render(fig)) pngs.push_back(fig.png);
  }
  if (dual && dual->mode != "realtime") {  // real time: the gains are not in beltforced's telemetry
    plot::Figure fig;
    fig.png = dir + "/gains.png";
    fig.title = "Gain adjustments of the dual fuzzy PID (paper Fig. 11); FC2 active where marked";
    fig.xlabel = "time (s)";
    fig.ylabel = "{/Symbol D}K";
    const std::string csv = dir + "/trace-" + run_key(dual->controller) + ".csv";
    fig.series = {{csv, 1, 12, "{/Symbol D}K_p", "lines lw 1.5"},
                  {csv, 1, 13, "{/Symbol D}K_i", "lines lw 1.5"},
                  {csv, 1, 14, "{/Symbol D}K_d", "lines lw 1.5"},
                  {csv, 1, 17, "FC2 on (1)", "steps lw 1 dt 3"}};
    if (plot::render(fig)) pngs.push_back(fig.png);
  }
  {
    plot::Figure fig;
    fig.png = dir + "/removal-depth.png";
    fig.title = "Removal depth distribution along the pass (paper Fig. 13); expected " +
                std::to_string(exp_mm * 1000).substr(0, 4) + " {/Symbol m}m";
    fig.xlabel = "removal depth ({/Symbol m}m)";
    fig.ylabel = "share of the pass (%)";
    fig.extra = {"set style fill transparent solid 0.45 noborder"};
    int col = 2;
    for (const auto& r : runs) {
      if (&r == dual || &r == trad)
        fig.series.push_back({dir + "/removal-histogram.csv", 1, col, r.controller.label, "boxes"});
      ++col;
    }
    if (plot::render(fig)) pngs.push_back(fig.png);
  }

  // --- summary ---
  std::ostringstream md;
  char line[1024];
  md << "# Simulated grinding cell: " << sc.name << "\n\n";
  std::snprintf(line, sizeof line,
                "F_ref %.1f N, RSI cycle %d ms, feed %.1f mm/s, belt %.0f m/s, contact stiffness %.2f N/mm, "
                "blade deviation %.2f mm, positioning error %.2f mm, sensor noise %.2f N, process noise %.2f N, seed %llu.\n\n",
                sc.f_ref_n, sc.cycle_ms, sc.feed_speed_mm_s, sc.belt_speed_m_s, sc.stiffness_n_mm, sc.deviation_mm,
                sc.positioning_error_mm, sc.sensor_noise_n, sc.process_noise_n, static_cast<unsigned long long>(sc.seed));
  md << line;
  if (const std::string r = realism_summary(sc); !r.empty()) md << r << "\n\n";
  md << "During the feed (steady grinding); force = the firmware's compensated normal force, true = the contact force.\n\n";
  md << "| controller | force band N | true band N | RMS err N | max abs err N | first-contact overshoot % | settling s | removal mean um | removal error % | removal MAD % | late RSI | faults | done |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    const auto& m = r.metrics;
    std::snprintf(line, sizeof line, "| %s | %.2f-%.2f | %.2f-%.2f | %.3f | %.3f | %.1f | %s | %.2f | %.1f | %.1f | %d | %d%s | %s |\n",
                  r.controller.label.c_str(), m.band_min, m.band_max, m.true_min, m.true_max, m.rms_error, m.max_abs_error,
                  m.overshoot_pct, m.settle_s >= 0 ? (std::to_string(m.settle_s).substr(0, 5)).c_str() : "-",
                  m.removal_mean_mm * 1000, m.removal_mean_error_pct, m.removal_mad_pct, m.late_packets, m.fault_count,
                  m.fault_count ? (" (" + m.first_fault + ")").c_str() : "", m.completed ? "yes" : "NO");
    md << line;
  }
  if (sc.passes > 1) {
    md << "\n" << sc.passes << " passes over the same blade" << (sc.pass_learning == "on" ? " (learned feedforward on)" : "")
       << "; the table is the last pass's. RMS err N per pass:\n\n";
    for (const auto& r : runs) {
      md << "- " << r.controller.label << ":";
      for (const double v : r.pass_rms) {
        std::snprintf(line, sizeof line, " %.3f", v);
        md << line;
      }
      md << "\n";
    }
  }
  if (!sc.actions.empty()) md << actions_section(runs);
  md << "\nThe paper's experiment (15 N) beside ours:\n\n";
  md << "| | paper: dual fuzzy PID | paper: traditional PID | ours: dual fuzzy PID + speed gain | ours: traditional PID + speed gain |\n|---|---|---|---|---|\n";
  auto band = [](const RunResult* r) {
    char b[64];
    if (!r) return std::string("-");
    std::snprintf(b, sizeof b, "%.1f-%.1f N", r->metrics.band_min, r->metrics.band_max);
    return std::string(b);
  };
  auto rem = [](const RunResult* r, bool mean) {
    char b[64];
    if (!r) return std::string("-");
    if (mean) std::snprintf(b, sizeof b, "%.4f mm", r->metrics.removal_mean_mm);
    else std::snprintf(b, sizeof b, "%.1f %% (MAD %.1f %%)", r->metrics.removal_mean_error_pct, r->metrics.removal_mad_pct);
    return std::string(b);
  };
  md << "| force band | 13-17 N | 10-20 N | " << band(dual) << " | " << band(trad) << " |\n";
  md << "| removal depth mean (expected 0.0362 mm) | 0.0372 mm | 0.0446 mm | " << rem(dual, true) << " | " << rem(trad, true)
     << " |\n";
  md << "| removal depth error | 3 % | 21 % | " << rem(dual, false) << " | " << rem(trad, false) << " |\n";
  const auto [rest_mean, rest_var] = rest_residual(sc, 20000, 30.0);
  std::snprintf(line, sizeof line,
                "\nSensor model check (the paper's Fig. 2): the firmware's compensated normal force out of contact over "
                "20000 random poses (+-30 deg) has mean %.4f N and variance %.4f N^2 (paper: -0.1896 N, 0.1918).\n",
                rest_mean, rest_var);
  md << line;
  const bool realtime = !runs.empty() && runs[0].mode == "realtime";
  if (realtime)
    md << "\nCell time and wall time (real time; 'late RSI' above is the robot emulator's count of cycles without an "
          "in-time reply, its <Delay>):\n\n| run | cell s | wall s (incl. start-up) | CPU s of the emulators | wall / cell | CPU / cell |\n|---|---|---|---|---|---|\n";
  else
    md << "\nSimulated time and speed (lockstep; 'late RSI' above is the robot emulator's count of replies that missed "
          "their cycle in virtual time):\n\n| run | simulated s | wall s | CPU s | faster than real time (wall) | (CPU) |\n|---|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    const auto& m = r.metrics;
    if (realtime)
      std::snprintf(line, sizeof line, "| %s | %.2f | %.3f | %.3f | %.2f | %.3f |\n", r.controller.label.c_str(), m.sim_s,
                    m.wall_s, m.cpu_s, m.sim_s > 0 ? m.wall_s / m.sim_s : 0.0, m.sim_s > 0 ? m.cpu_s / m.sim_s : 0.0);
    else
      std::snprintf(line, sizeof line, "| %s | %.2f | %.3f | %.3f | %.0fx | %.0fx |\n", r.controller.label.c_str(), m.sim_s,
                    m.wall_s, m.cpu_s, m.wall_s > 0 ? m.sim_s / m.wall_s : 0.0, m.cpu_s > 0 ? m.sim_s / m.cpu_s : 0.0);
    md << line;
  }
  md << "\nPlots:";
  for (const auto& p : pngs) md << " `" << p.substr(p.find_last_of('/') + 1) << "`";
  md << "; traces: `trace-*.csv`, `removal-*.csv`. Model and its limits: docs/cell-simulation.md.\n";
  std::ofstream(dir + "/summary.md") << md.str();
  return md.str();
}

}  // namespace bf::cellsim
