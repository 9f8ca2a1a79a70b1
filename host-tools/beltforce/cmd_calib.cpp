// `beltforce calib`: identify the 12 gravity-compensation parameters from a CSV of static poses,
// or write a simulated CSV to try it on (docs/gravity-compensation.md, docs/calibration-csv.md).
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "firmware/fixed/trig.hpp"
#include "host-tools/beltforce/command.hpp"
#include "host-tools/lib/calib/calib_csv.hpp"
#include "host-tools/lib/calib/fixed_check.hpp"
#include "host-tools/lib/calib/identify.hpp"
#include "host-tools/lib/calib/param_file.hpp"
#include "host-tools/lib/calib/simulate.hpp"

namespace {

using namespace bf::calib;

// Option values: plain decimal numbers only (std::stod took "0x10" and printed "stod" for "abc").
double number_arg(const std::string& opt, const std::string& v) {
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || !decimal_text(v) || end != v.c_str() + v.size() || errno == ERANGE || !std::isfinite(d))
    throw std::invalid_argument(opt + " wants a decimal number, got '" + v + "'");
  return d;
}
long long integer_arg(const std::string& opt, const std::string& v) {
  const double d = number_arg(opt, v);
  if (d != std::floor(d) || std::fabs(d) > 1e15) throw std::invalid_argument(opt + " wants an integer, got '" + v + "'");
  return static_cast<long long>(d);
}

Eigen::Vector3d parse_abc(const std::string& s, const std::string& opt) {
  Eigen::Vector3d v;
  char c1 = 0, c2 = 0;
  std::istringstream in(s);
  if (!(in >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',' || !in.eof() || !v.allFinite() ||
      s.find_first_of("xXnN") != std::string::npos)
    throw std::invalid_argument(opt + " wants A,B,C in degrees, got '" + s + "'");
  if (v.cwiseAbs().maxCoeff() > 360.0) throw std::invalid_argument(opt + ": angles are within +-360 deg, got '" + s + "'");
  return v;
}

void print_usage() {
  std::printf(
      "usage: beltforce calib --csv FILE [--out params.txt] [--sensor-abc A,B,C] [--belt-abc A,B,C] [--cond-warn X]\n"
      "                       [--fit joint|linear] [--force-sigma N] [--torque-sigma N*M] [--outlier-sigmas X]\n"
      "                       [--suggest K] [--a-range DEG] [--b-range DEG] [--c-range DEG]\n"
      "       beltforce calib --simulate N [--noise SIGMA_N] [--torque-noise SIGMA_NM] [--seed S]\n"
      "                       [--a-range DEG] [--b-range DEG] [--c-range DEG]\n"
      "                       [--out poses.csv]\n"
      "       beltforce calib --fixed-check N [--seed S]\n"
      "       beltforce calib --compare-fits K [--simulate N] [--noise SIGMA_N] [--seed S] [--*-range DEG]\n"
      "Identifies the gravity-compensation parameters (zero drift f/m, tool weight, centre of gravity,\n"
      "base tilt phi/varphi) from N >= 6 static poses; prints them with the residuals after\n"
      "compensation, the pose set's condition numbers and advice on poses to add; --out writes a\n"
      "`name = value` parameter file. --fit joint (default): weighted non-linear least squares of all 12\n"
      "parameters on forces and torques (Levenberg-Marquardt from the linear fit), each residual divided\n"
      "by its noise level (--force-sigma/--torque-sigma, default estimated from the linear fit's\n"
      "residuals); prints each parameter's standard deviation and the K (--suggest, default 3) poses of\n"
      "an A/B/C grid (+- the --*-range options, default 180/75/180; step 30, refined to 7.5) that shrink the largest\n"
      "relative one most. --fit linear: the two-stage linear least squares alone. Poses whose\n"
      "leave-one-out residual lies beyond --outlier-sigmas (default 5) robust sigmas are warned about.\n"
      "--sensor-abc: fixed sensor-in-flange rotation; --belt-abc:\n"
      "taught belt frame (for the belt-normal residual). --simulate writes a demo CSV from the\n"
      "parameters of docs/gravity-compensation.md: poses uniform in A +-180, B +-75, C +-180 deg unless\n"
      "narrowed by the --*-range options; torque noise default SIGMA_N * 10/290 m (Mini45 SI-290-10).\n"
      "--fixed-check compares the firmware's fixed-point compensation with the double model on N random\n"
      "poses and tools (noise-free sensor plus a known contact wrench) and prints the largest errors,\n"
      "and sincos_deg against std::sin/cos at every Q15.16 angle of a turn.\n"
      "--compare-fits simulates K data sets (seeds S..S+K-1, N poses each, default 20) and counts how often\n"
      "each fit gets both base-tilt angles within 0.05 deg, and how often the joint fit's 3-sigma covers the error.\n"
      "CSV format: docs/calibration-csv.md.\n");
}

void print_stats_row(const char* name, const Stats& s, const char* unit) {
  std::printf("| %-18s | %+10.4f | %10.4g | %9.4f | %s |\n", name, s.mean, s.variance, s.max_abs, unit);
}

int run_identify(const std::string& csv, const std::string& out, const IdentifyOptions& opt, const ParamRows& rows) {
  const std::vector<Sample> samples = read_calib_csv_file(csv);
  const Identification id = identify(samples, opt);
  const GravityParams& p = id.params;
  std::printf("%zu static poses from %s\n", samples.size(), csv.c_str());
  if (id.fit == FitMethod::Joint) {
    std::printf("fit: joint (weighted non-linear least squares of forces and torques, Levenberg-Marquardt from the "
                "linear fit; %d iterations%s)\n",
                id.iterations, id.converged ? ", converged" : ", NOT converged");
    std::printf("weights: force sigma %.4g N, torque sigma %.4g N*m (%s); residual scale %.3f (sqrt(chi^2 / (6N - 12)))\n\n",
                id.noise.force_n, id.noise.torque_nm,
                id.noise_estimated ? "estimated from the linear fit's residuals unless given" : "given", id.residual_scale);
  } else {
    std::printf("fit: linear (two-stage linear least squares; no standard deviations: --fit joint gives them)\n\n");
  }
  auto sd = [&](int k, const char* fmt) {
    static char buf[32];
    if (!id.have_stddev) return "-";
    std::snprintf(buf, sizeof buf, fmt, id.stddev[k]);
    return static_cast<const char*>(buf);
  };
  std::printf("| parameter | value | std dev | unit |\n|---|---|---|---|\n");
  const char* fn[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) std::printf("| zero drift f%s | %+.4f | %s | N |\n", fn[i], p.f0[i], sd(kF0x + i, "%.4f"));
  for (int i = 0; i < 3; ++i) std::printf("| zero drift m%s | %+.5f | %s | N*m |\n", fn[i], p.m0[i], sd(kM0x + i, "%.5f"));
  std::printf("| tool weight g | %.4f | %s | N (%.4f kg at 9.80665) |\n", p.weight_n, sd(kWeight, "%.4f"), p.weight_n / 9.80665);
  for (int i = 0; i < 3; ++i)
    std::printf("| centre of gravity %s | %+.3f | %s | mm (sensor frame) |\n", fn[i], p.cog_mm[i], sd(kCogX + i, "%.3f"));
  std::printf("| base tilt phi (about X) | %+.4f | %s | deg |\n", p.tilt_x_deg, sd(kTiltX, "%.4f"));
  std::printf("| base tilt varphi (about Y) | %+.4f | %s | deg |\n\n", p.tilt_y_deg, sd(kTiltY, "%.4f"));

  std::printf("residuals after compensation on the calibration poses (variance: unbiased):\n");
  std::printf("| quantity           |       mean |   variance |   max|x|  | unit |\n|---|---|---|---|---|\n");
  const char* rn[6] = {"Fx (sensor)", "Fy (sensor)", "Fz (sensor)", "Tx (sensor)", "Ty (sensor)", "Tz (sensor)"};
  for (std::size_t k = 0; k < 6; ++k) print_stats_row(rn[k], id.residual[k], k < 3 ? "N" : "N*m");
  print_stats_row("|F| (sensor)", id.force_norm, "N");
  print_stats_row("F normal (belt z)", id.belt_normal, "N, N^2");
  if (id.loo_done) {
    print_stats_row("|F| leave-one-out", id.loo_force_norm, "N");
    print_stats_row("F normal, l-o-o", id.loo_belt_normal, "N, N^2");
  }
  std::printf("(paper, Fig. 2: contact force after compensation mean -0.1896 N, variance 0.1918)\n\n");
  std::printf(
      "condition (column-normalised): forces %.3g, torques %.3g (advice above %.3g)\n"
      "gravity directions in the sensor frame: span %.1f deg, within %.1f deg of their mean\n",
      id.cond_force, id.cond_torque, opt.cond_warn, id.spread_deg, id.cone_deg);
  if (id.advice.empty()) std::printf("pose set: well conditioned\n");
  for (const auto& a : id.advice) std::printf("advice: %s\n", a.c_str());
  if (id.worst_param >= 0 && !id.next_poses.empty()) {
    const int w = id.worst_param;
    std::printf("next poses: the largest relative std dev is %s, %.4g %s (%.2f of its %.3g %s requirement); teach\n"
                "these (A B C, flange, deg; A +-%g B +-%g C +-%g, grid step %g refined to %g) to shrink it most, each\n"
                "assuming the ones above it added:\n",
                param_label(w), id.stddev[w], param_unit(w), id.worst_relative, param_tolerance(w, p), param_unit(w),
                opt.candidates.a_range_deg, opt.candidates.b_range_deg, opt.candidates.c_range_deg, opt.candidates.step_deg,
                opt.candidates.refine_deg);
    for (const auto& s : id.next_poses)
      std::printf("  %7.1f %6.1f %7.1f   -> std dev %.4g %s\n", s.abc_deg[0], s.abc_deg[1], s.abc_deg[2], s.stddev_after,
                  param_unit(w));
  }
  if (id.loo_done) {
    static const char* comp[6] = {"Fx", "Fy", "Fz", "Tx", "Ty", "Tz"};
    if (id.outliers.empty())
      std::printf("outlier test (leave-one-out residuals, %.3g robust sigmas = %.3g N, %.3g N*m): none\n", opt.outlier_sigmas,
                  opt.outlier_sigmas * id.robust_sigma_f, opt.outlier_sigmas * id.robust_sigma_t);
    for (const auto& o : id.outliers) {
      const std::string where = o.line > 0 ? "line " + std::to_string(o.line) : "pose " + std::to_string(o.index + 1);
      std::printf("warning: %s: %s is an outlier: its %s is %.1f robust sigmas (%.3g %s) from what the other poses predict "
                  "(threshold %.3g): did the tool move, touch something, or was the line mistyped? Check it, or remove it "
                  "and run again\n",
                  csv.c_str(), where.c_str(), comp[o.component], o.score,
                  o.score * (o.component < 3 ? id.robust_sigma_f : id.robust_sigma_t), o.component < 3 ? "N" : "N*m",
                  opt.outlier_sigmas);
    }
  }

  // Gravity should point down in the robot's base frame (|phi| <= 90 deg): otherwise every wrench
  // sign is flipped, or the robot hangs from the ceiling (then the identified tilt is right).
  if (std::fabs(p.tilt_x_deg) > 90.0)
    std::printf("warning: gravity points up in the robot's base frame (phi %+.2f deg): are the wrench signs flipped "
                "(sensor frame)? A ceiling-mounted robot gives this too, and then it is right\n",
                p.tilt_x_deg);

  // Nothing is written unless every value fits the device's parameter table and the firmware's checks.
  std::vector<std::string> problems = range_problems(p, rows);
  const bf::Fault f = bf::sensing::validate(to_config(p));
  if (f != bf::Fault::None)
    problems.push_back("the firmware's check refuses the set (fault " + std::to_string(static_cast<unsigned>(f)) + ")");
  if (!problems.empty()) {
    for (const auto& m : problems) std::printf("error: %s\n", m.c_str());
    std::printf("error: the identified parameters are outside the device's ranges: check the poses%s\n",
                out.empty() ? "" : "; nothing written");
    return 1;
  }
  if (!out.empty()) {
    std::ofstream o(out);
    if (!o) throw std::runtime_error("cannot write '" + out + "'");
    write_param_file(o, p, "identified by `beltforce calib` from " + csv + " (" + std::to_string(samples.size()) + " poses)",
                     rows);
    std::printf("wrote %s\n", out.c_str());
    std::printf("to load them into the device: beltforce param --can IF %s then save\n", param_commands(p, rows).c_str());
    if (!rows.sensor_abc || !rows.belt_abc)
      std::printf("(%s%s%s not in it: not given here, the device keeps its own)\n", rows.sensor_abc ? "" : "gravity.sensor_abc_deg",
                  !rows.sensor_abc && !rows.belt_abc ? " and " : "", rows.belt_abc ? "" : "belt.abc_deg");
  }
  return 0;
}

int run_simulate(const SimOptions& sim, const std::string& out) {
  const GravityParams truth = demo_params();
  const std::vector<Sample> s = simulate_samples(truth, sim);
  std::ostringstream csv;
  csv << "# simulated by `beltforce calib --simulate " << sim.poses << " --noise " << sim.noise_n << "`, seed "
      << sim.seed << ", torque noise " << (sim.noise_nm < 0 ? matched_torque_noise(sim.noise_n) : sim.noise_nm)
      << " N*m\n";
  std::ostringstream truth_txt;
  write_param_file(truth_txt, truth);
  std::istringstream tl(truth_txt.str());
  for (std::string l; std::getline(tl, l);)
    if (l.rfind("gravity.", 0) == 0) csv << "# truth: " << l << "\n";
  write_calib_csv(csv, s);
  if (out.empty()) {
    std::cout << csv.str();
  } else {
    std::ofstream o(out);
    if (!o) throw std::runtime_error("cannot write '" + out + "'");
    o << csv.str();
    std::printf("wrote %d simulated poses to %s\n", sim.poses, out.c_str());
  }
  return 0;
}

// Both fits on K simulated data sets: the figures of docs/gravity-compensation.md, "Joint fit".
int run_compare(int sets, SimOptions sim, IdentifyOptions opt) {
  const GravityParams truth = demo_params();
  opt.leave_one_out = false;
  opt.suggest_poses = 0;
  int ok[2] = {0, 0}, covered[2] = {0, 0};
  double worst[2] = {0, 0};
  double worst_group[2][4] = {};  // weight %, CoG mm, zero force N, zero torque N*m
  const std::uint64_t first = sim.seed;
  for (int k = 0; k < sets; ++k) {
    sim.seed = first + static_cast<std::uint64_t>(k);
    const std::vector<Sample> s = simulate_samples(truth, sim);
    for (int m = 0; m < 2; ++m) {
      opt.fit = m == 0 ? FitMethod::Joint : FitMethod::Linear;
      const Identification id = identify(s, opt);
      const double ex = std::fabs(id.params.tilt_x_deg - truth.tilt_x_deg), ey = std::fabs(id.params.tilt_y_deg - truth.tilt_y_deg);
      ok[m] += std::fmax(ex, ey) <= 0.05 ? 1 : 0;
      worst[m] = std::fmax(worst[m], std::fmax(ex, ey));
      const double e[4] = {std::fabs(id.params.weight_n - truth.weight_n) / truth.weight_n * 100.0,
                           (id.params.cog_mm - truth.cog_mm).cwiseAbs().maxCoeff(), (id.params.f0 - truth.f0).cwiseAbs().maxCoeff(),
                           (id.params.m0 - truth.m0).cwiseAbs().maxCoeff()};
      for (int g = 0; g < 4; ++g) worst_group[m][g] = std::fmax(worst_group[m][g], e[g]);
      if (m == 0) {
        covered[0] += ex <= 3 * id.stddev[kTiltX] ? 1 : 0;
        covered[1] += ey <= 3 * id.stddev[kTiltY] ? 1 : 0;
      }
    }
  }
  std::printf("%d simulated data sets (seeds %llu..%llu), %d poses, force noise %.4g N, torque noise %.4g N*m:\n", sets,
              static_cast<unsigned long long>(first), static_cast<unsigned long long>(first + static_cast<std::uint64_t>(sets) - 1),
              sim.poses, sim.noise_n, sim.noise_nm < 0 ? matched_torque_noise(sim.noise_n) : sim.noise_nm);
  std::printf("  both base-tilt angles within 0.05 deg: joint %d, linear %d (worst angle error joint %.4f, linear %.4f deg)\n",
              ok[0], ok[1], worst[0], worst[1]);
  std::printf("  joint fit |error| <= 3 std dev: phi %d, varphi %d of %d\n", covered[0], covered[1], sets);
  for (int m = 0; m < 2; ++m)
    std::printf("  worst %s: weight %.3f %%, CoG %.3f mm, zero force %.4f N, zero torque %.5f N*m, base tilt %.4f deg\n",
                m == 0 ? "joint " : "linear", worst_group[m][0], worst_group[m][1], worst_group[m][2], worst_group[m][3], worst[m]);
  return 0;
}

int run_calib_cmd(const bf::cli::Args& args) {
  IdentifyOptions opt;
  bool help = false;
  SimOptions sim;
  std::string csv, out;
  ParamRows rows{false, false};  // the frames only when given
  bool simulate = false;
  int fixed_check = 0, compare = 0;
  try {  // argument errors are usage errors (exit 2); data errors below propagate (exit 1)
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      auto next = [&]() -> std::string {
        if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + a);
        return args[++i];
      };
      if (a == "--help" || a == "-h")
        help = true;
      else if (a == "--csv")
        csv = next();
      else if (a == "--out")
        out = next();
      else if (a == "--sensor-abc") {
        opt.sensor_abc_deg = parse_abc(next(), a);
        rows.sensor_abc = true;
      } else if (a == "--belt-abc") {
        opt.belt_abc_deg = parse_abc(next(), a);
        rows.belt_abc = true;
      } else if (a == "--cond-warn")
        opt.cond_warn = number_arg(a, next());
      else if (a == "--fit") {
        const std::string v = next();
        if (v == "joint")
          opt.fit = FitMethod::Joint;
        else if (v == "linear")
          opt.fit = FitMethod::Linear;
        else
          throw std::invalid_argument("--fit wants 'joint' or 'linear', got '" + v + "'");
      } else if (a == "--force-sigma" || a == "--torque-sigma") {
        const double v = number_arg(a, next());
        if (!(v > 0)) throw std::invalid_argument(a + " wants a noise level > 0");
        (a == "--force-sigma" ? opt.force_sigma_n : opt.torque_sigma_nm) = v;
      } else if (a == "--outlier-sigmas") {
        opt.outlier_sigmas = number_arg(a, next());
        if (!(opt.outlier_sigmas > 0)) throw std::invalid_argument("--outlier-sigmas wants a number > 0");
      } else if (a == "--suggest") {
        const long long v = integer_arg(a, next());
        if (v < 0 || v > 10) throw std::invalid_argument("--suggest wants 0..10 poses");
        opt.suggest_poses = static_cast<int>(v);
      } else if (a == "--simulate") {
        simulate = true;
        sim.poses = static_cast<int>(integer_arg(a, next()));
      } else if (a == "--fixed-check")
        fixed_check = static_cast<int>(integer_arg(a, next()));
      else if (a == "--compare-fits") {
        const long long v = integer_arg(a, next());
        if (v < 1 || v > 100000) throw std::invalid_argument("--compare-fits wants 1..100000 data sets");
        compare = static_cast<int>(v);
      } else if (a == "--noise")
        sim.noise_n = number_arg(a, next());
      else if (a == "--torque-noise")
        sim.noise_nm = number_arg(a, next());
      else if (a == "--seed") {
        const long long v = integer_arg(a, next());
        if (v < 0) throw std::invalid_argument("--seed wants an integer >= 0");
        sim.seed = static_cast<unsigned long long>(v);
      } else if (a == "--a-range")  // simulated poses, and where next poses are looked for
        sim.a_range_deg = opt.candidates.a_range_deg = number_arg(a, next());
      else if (a == "--b-range")
        sim.b_range_deg = opt.candidates.b_range_deg = number_arg(a, next());
      else if (a == "--c-range")
        sim.c_range_deg = opt.candidates.c_range_deg = number_arg(a, next());
      else
        throw std::invalid_argument("unknown argument '" + a + "' (see --help)");
    }
  } catch (const std::exception& e) {  // std::stod & co. throw invalid_argument / out_of_range
    std::fprintf(stderr, "beltforce calib: %s\n", e.what());
    return 2;
  }
  if (help) {
    print_usage();
    return 0;
  }
  if (fixed_check > 0) {
    const FixedCheck c = check_fixed_against_double(fixed_check, sim.seed);
    std::printf(
        "fixed-point vs double compensation, %d random poses (seed %llu):\n"
        "  max |force error|   %.3g N\n  max |torque error|  %.3g N*m\n"
        "  max |force - true contact| %.3g N (includes Q15.16 rounding of inputs)\n",
        c.poses, static_cast<unsigned long long>(sim.seed), c.max_force_err_n, c.max_torque_err_nm,
        c.max_contact_err_n);
    std::printf("sincos_deg: max |error| over all %d Q15.16 angles of a turn: %.3g (stated bound %.3g)\n", 360 << 16,
                trig_max_error_exhaustive(), bf::fx::kTrigMaxError);
    return 0;
  }
  if (compare > 0) {
    if (sim.poses < 6 || sim.noise_n < 0) throw std::invalid_argument("--compare-fits wants --simulate N >= 6 and --noise >= 0");
    return run_compare(compare, sim, opt);
  }
  if (simulate == !csv.empty()) {
    print_usage();
    return 2;
  }
  if (simulate) {
    if (sim.poses < 1 || sim.noise_n < 0) throw std::invalid_argument("--simulate wants N >= 1 and --noise >= 0");
    return run_simulate(sim, out);
  }
  return run_identify(csv, out, opt, rows);
}

const bf::cli::Registration reg{"calib", "identify gravity-compensation parameters from static poses (CSV)",
                                &run_calib_cmd};

}  // namespace
