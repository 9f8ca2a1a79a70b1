#include "host-tools/lib/cell_sim/cell_run.hpp"

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <random>

#include "firmware/app/cell_loop.hpp"
#include "firmware/control/defaults.hpp"
#include "firmware/sensing/gravity_compensation.hpp"

namespace bf::cellsim {

using fx::q16;
using namespace fx::literals;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.80665;

// KUKA R(A, B, C) = Rz(A) Ry(B) Rx(C), double (the sensor model's own, independent of firmware/).
Eigen::Matrix3d kuka_rot(double a_deg, double b_deg, double c_deg) {
  const double a = a_deg * kPi / 180, b = b_deg * kPi / 180, c = c_deg * kPi / 180;
  return (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(c, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// The tool as it really is (what the sensor model uses) and as identified (what the firmware
// is configured with: the identification left a small error, like any on-site calibration).
struct ToolTruth {
  double weight_n;
  Eigen::Vector3d cog_mm{0.0, 0.0, 95.0};       // blade holder + blade, sensor frame
  Eigen::Vector3d contact_mm{0.0, 0.0, 180.0};  // where the belt touches the blade, sensor frame
  Eigen::Matrix<double, 6, 1> zero;             // zero drift + preload
};

q16 qd(double v) { return q16::from_double(v); }

ToolTruth make_tool(const Scenario& sc) {
  ToolTruth tool;
  tool.weight_n = sc.tool_mass_kg * kG;
  tool.zero << 1.8, -2.4, 3.1, 0.06, -0.04, 0.02;
  return tool;
}

// The firmware's gravity parameters: the tool as identified on site. The identification's
// residual (the paper's Fig. 2 mean) shows as an offset of the normal force at rest (the sensor's
// Z points into the belt in the grinding pose (C = 180), hence the sign).
void configure_identified(sensing::GravityConfig& g, const ToolTruth& tool, const Scenario& sc) {
  g.weight_n = qd(tool.weight_n);
  g.cog_mm = {qd(tool.cog_mm.x()), qd(tool.cog_mm.y()), qd(tool.cog_mm.z())};
  for (int i = 0; i < 6; ++i) g.zero[static_cast<std::size_t>(i)] = qd(tool.zero(i));
  g.zero[2] = qd(tool.zero(2) + sc.residual_mean_n);
}

// Raw sensor reading: contact force (belt frame, normal `f_normal_seen`, drag `f_drag`) + tool
// gravity + zero drift + white noise, in the sensor frame, for the flange orientation (A, B, C).
template <class Rng>
Wrench6 sensor_reading(const ToolTruth& tool, const Scenario& sc, double b_deg, double a_deg, double c_deg,
                       double f_normal_seen, double f_drag, Rng& rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Matrix3d r_s = kuka_rot(a_deg, b_deg, c_deg);  // sensor = flange (R_fs = I), belt = base (R1 = I)
  const Eigen::Vector3d f_belt(-f_drag, 0.0, f_normal_seen);
  const Eigen::Vector3d f_sensor = r_s.transpose() * f_belt;
  const Eigen::Vector3d t_sensor = tool.contact_mm.cross(f_sensor) / 1000.0;
  const Eigen::Vector3d g_sensor = r_s.transpose() * Eigen::Vector3d(0, 0, -tool.weight_n);
  const Eigen::Vector3d tg_sensor = tool.cog_mm.cross(g_sensor) / 1000.0;
  Wrench6 raw;
  for (int i = 0; i < 3; ++i) {
    raw[static_cast<std::size_t>(i)] = qd(f_sensor(i) + g_sensor(i) + tool.zero(i) + sc.sensor_noise_n * noise(rng));
    raw[static_cast<std::size_t>(i + 3)] =
        qd(t_sensor(i) + tg_sensor(i) + tool.zero(i + 3) + sc.sensor_noise_n * 0.002 * noise(rng));
  }
  return raw;
}

}  // namespace

std::pair<double, double> rest_residual(const Scenario& sc, int samples, double range_deg) {
  const ToolTruth tool = make_tool(sc);
  sensing::GravityConfig g{};
  configure_identified(g, tool, sc);
  std::mt19937_64 rng(sc.seed * 31 + 7);
  std::uniform_real_distribution<double> u(-range_deg, range_deg);
  ColouredNoise residual(sc.seed * 7919 + 4, sc.residual_std_n, 0.5, sc.cycle_ms / 1000.0);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < samples; ++i) {
    const double a = u(rng), b = sc.presentation_b_deg + u(rng), c = 180.0 + u(rng);
    const Wrench6 raw = sensor_reading(tool, sc, b, a, c, residual.next(), 0.0, rng);
    const Pose6 pose{0_q16, 0_q16, 0_q16, qd(a), qd(b), qd(c)};
    const double f = sensing::compensate(g, raw, pose)[2].to_double();
    sum += f;
    sum2 += f * f;
  }
  const double mean = sum / samples;
  return {mean, sum2 / samples - mean * mean};
}

std::vector<ControllerChoice> controllers_of(const Scenario& sc) {
  static const std::map<std::string, std::string> labels{{"dual", "dual fuzzy PID"},
                                                         {"fc1", "fuzzy PID (FC1)"},
                                                         {"traditional", "traditional PID"},
                                                         {"pid_a", "PID A"},
                                                         {"pid_b", "PID B"}};
  std::vector<ControllerChoice> v;
  for (const auto& k : sc.controllers) {
    if (sc.speed_gain == "on" || sc.speed_gain == "both") v.push_back({k, labels.at(k) + " + speed gain", true});
    if (sc.speed_gain == "off" || sc.speed_gain == "both") v.push_back({k, labels.at(k), false});
  }
  return v;
}

app::CellConfig cell_config_for(const Scenario& sc, const ControllerChoice& c) {
  app::CellConfig cfg = app::default_cell_config();
  if (c.key == "fc1") cfg.pid.mode = control::TuningMode::Fc1;
  // "Traditional PID": the fixed gains `beltforce step --tune-pid` finds (smallest ITAE on the
  // 15 N step with the speed gain loop, overshoot <= 10 %, Ki = Ki0): the paper's trial and error.
  if (c.key == "traditional") cfg.pid = control::fixed_gain_config(0.2_q16, 0.24_q16, 0.1_q16);
  if (c.key == "pid_a") cfg.pid = control::fixed_gain_config(0.35_q16, 0.2_q16, 0.1_q16);
  if (c.key == "pid_b") cfg.pid = control::fixed_gain_config(0.1_q16, 0.2_q16, 0.15_q16);
  cfg.speed_gain.enabled = c.speed_gain;
  const auto cycle_us = static_cast<std::uint32_t>(sc.cycle_ms * 1000);
  cfg.cycle_us = cfg.pid.tc_us = cfg.speed_gain.tc_us = cycle_us;
  cfg.f_ref_n = qd(sc.f_ref_n);
  cfg.f_ref_ramp_n_per_s = qd(sc.f_ref_ramp_n_s);
  cfg.max_total_mm = qd(sc.max_total_correction_mm);
  cfg.contact_stiffness_n_per_mm = qd(sc.stiffness_n_mm);
  return cfg;
}

RunResult run_cell(const Scenario& sc, const BladeProfile& profile, const ControllerChoice& choice,
                   const app::CellConfig* config) {
  const auto wall0 = std::chrono::steady_clock::now();
  RunResult res;
  res.controller = choice;
  ProcessModel process(sc, profile);
  const double dt = sc.cycle_ms / 1000.0;

  // --- the tool, true and identified ---
  const ToolTruth tool = make_tool(sc);
  app::CellConfig cfg = config ? *config : cell_config_for(sc, choice);
  configure_identified(cfg.gravity, tool, sc);

  const app::CellModel model = app::prepare(cfg);
  app::CellLoopState st{};
  app::init(cfg, st);

  // --- robot model: RELATIVE RKorr along the belt normal (Z of base = Z_T), one cycle of
  // transport delay, first-order position loop T_s, integrated on a fine sub-step ---
  std::deque<double> pipeline(static_cast<std::size_t>(sc.delay_cycles), 0.0);
  double z_cmd = sc.approach_gap_mm, z = sc.approach_gap_mm;  // + = away from the belt; 0 touches
  double f_sensed = 0.0;                                      // after the sensing lag T_d
  const int sub = 10;
  const double h = dt / sub;
  const double a_s = sc.t_s_ms > 0 ? std::exp(-h / (sc.t_s_ms / 1000.0)) : 0.0;
  const double a_d = sc.t_d_ms > 0 ? std::exp(-h / (sc.t_d_ms / 1000.0)) : 0.0;
  std::mt19937_64 rng(sc.seed * 104729 + std::hash<std::string>{}(choice.key) % 1000);
  // The slowly varying part of the compensation residual (pose- and temperature-dependent model
  // error): band-limited, correlation time 0.5 s; its mean is in the identified zero drift.
  ColouredNoise residual(sc.seed * 7919 + 4, sc.residual_std_n, 0.5, dt);

  // --- the robot program: approach, dwell in contact, feed along the profile, retract ---
  enum class Phase { Start, Approaching, Dwell, Feed, Retracting, Done } phase = Phase::Start;
  double s = 0.0, t = 0.0, t_contact = -1, t_feed = -1, peak_before_feed = 0;
  const double t_max = 8.0 + profile.length_mm() / sc.feed_speed_mm_s + sc.dwell_s;
  double settle_candidate = -1;
  double sum_sq = 0;
  int n_feed = 0;
  bool first_feed = true;
  RunMetrics& m = res.metrics;
  m.band_min = m.true_min = 1e9;
  m.band_max = m.true_max = -1e9;

  while (t < t_max && phase != Phase::Done) {
    // --- plant: true contact force at the robot's position, into the sensor's frame ---
    const ProfilePoint pp = profile.at(s);
    const double f_true = process.contact_force_n(-z, s);
    const double f_proc = f_true > 0 ? std::max(0.0, f_true + process.process_noise_n()) : 0.0;
    const double b_deg = sc.presentation_b_deg + pp.normal_deg;
    const Pose6 pose{qd(s), 0_q16, qd(z), 0_q16, qd(b_deg), 180_q16};
    // Contact wrench on the blade in the belt frame: normal force out of the belt (+Z_T) as the
    // sensor and its compensation report it, and the belt's drag along the feed (ratio 0.4).
    const Wrench6 raw = sensor_reading(tool, sc, b_deg, 0.0, 180.0, f_sensed + residual.next(), 0.4 * f_sensed, rng);

    // --- firmware: perception (eqs. 1-3) and the cell loop ---
    app::CellInputs in;
    in.force.belt = sensing::compensate(cfg.gravity, raw, pose);
    in.force.health.valid = true;
    in.force.health.age_us = 500;
    in.robot_pose = pose;
    in.robot_delay_present = true;
    in.robot_delay = 0;
    if (phase == Phase::Start && t == 0.0) in.command = {app::CommandKind::Enable, q16::one()};
    if (phase == Phase::Start && t >= 0.05) {
      in.command = {app::CommandKind::Approach, {}};
      phase = Phase::Approaching;
    }
    if (phase == Phase::Feed && s >= profile.length_mm()) {
      in.command = {app::CommandKind::Retract, {}};
      phase = Phase::Retracting;
    }
    const auto c0 = std::chrono::steady_clock::now();
    const app::CellOutputs out = app::step(cfg, model, st, in);
    const double step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - c0).count();
    m.max_step_us = std::max(m.max_step_us, step_us);
    if (step_us > dt * 1e6) ++m.late_packets;
    if (out.fault != Fault::None) {
      ++m.fault_count;
      if (m.first_fault == "none") {
        const auto* info = fault_info(out.fault);
        m.first_fault = info ? std::string(info->name) : std::to_string(static_cast<int>(out.fault));
      }
    }

    // --- program phases ---
    if (phase == Phase::Approaching && out.state == app::CellState::Force) {
      phase = Phase::Dwell;
      t_contact = t;
    }
    if (phase == Phase::Dwell) {
      peak_before_feed = std::max(peak_before_feed, f_true);
      if (t - t_contact >= sc.f_ref_n / sc.f_ref_ramp_n_s + sc.dwell_s) {
        phase = Phase::Feed;
        t_feed = t;
      }
    }
    if (phase == Phase::Retracting && out.state == app::CellState::Idle) {
      phase = Phase::Done;
      m.completed = true;
    }
    if (out.state == app::CellState::Fault) phase = phase == Phase::Done ? phase : Phase::Retracting;

    // --- metrics over the feed (steady grinding) ---
    const double f_meas = out.f_normal_n.to_double();
    if (t_contact >= 0 && phase != Phase::Approaching) {
      const double err = std::fabs(f_meas - sc.f_ref_n);
      if (err > 0.05 * sc.f_ref_n) settle_candidate = -1;
      else if (settle_candidate < 0) settle_candidate = t;
    }
    if (phase == Phase::Feed) {
      if (first_feed) {
        m.settle_s = settle_candidate >= 0 ? settle_candidate - t_contact : -1;
        first_feed = false;
      }
      process.add_removal_sample(s, f_proc, dt);
      const double e = f_meas - sc.f_ref_n;
      sum_sq += e * e;
      ++n_feed;
      m.max_abs_error = std::max(m.max_abs_error, std::fabs(e));
      m.band_min = std::min(m.band_min, f_meas);
      m.band_max = std::max(m.band_max, f_meas);
      m.true_min = std::min(m.true_min, f_proc);
      m.true_max = std::max(m.true_max, f_proc);
      s += sc.feed_speed_mm_s * dt;
    }

    res.trace.push_back({t, s, static_cast<int>(out.state), out.f_ref_now_n.to_double(), f_meas, f_proc,
                         out.step_belt_mm.to_double(), out.u_limit_mm.to_double(), out.pid.gains.kp.to_double(),
                         out.pid.gains.ki.to_double(), out.pid.gains.kd.to_double(), out.pid.dkp.to_double(),
                         out.pid.dki.to_double(), out.pid.dkd.to_double(), out.pid.lambda_p.to_double(),
                         out.pid.lambda_d.to_double(), out.pid.fc2_on ? 1 : 0, static_cast<int>(out.fault)});

    // --- robot: apply this cycle's RELATIVE correction (Z of the correction frame = base = belt) ---
    double applied = out.rkorr.z.to_double();
    if (!pipeline.empty()) {
      pipeline.push_back(applied);
      applied = pipeline.front();
      pipeline.pop_front();
    }
    z_cmd += applied;
    for (int i = 0; i < sub; ++i) {
      z = a_s * z + (1 - a_s) * z_cmd;
      const double f_now = process.contact_force_n(-z, s);
      f_sensed = a_d * f_sensed + (1 - a_d) * f_now;
    }
    t += dt;
  }

  m.sim_s = t;
  m.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  m.overshoot_pct = std::max(0.0, (peak_before_feed - sc.f_ref_n) / sc.f_ref_n * 100.0);
  if (n_feed > 0) m.rms_error = std::sqrt(sum_sq / n_feed);
  // Removal along the pass, leaving out one contact length at each end (entry/exit of the patch).
  res.removal = process.removal_profile(sc.contact_length_mm, profile.length_mm() - sc.contact_length_mm, 0.1);
  m.removal_expected_mm = process.expected_removal_mm();
  if (!res.removal.empty()) {
    double sum = 0, mad = 0;
    m.removal_min_mm = 1e9;
    m.removal_max_mm = -1e9;
    for (const auto& [ss, d] : res.removal) {
      sum += d;
      mad += std::fabs(d - m.removal_expected_mm);
      m.removal_min_mm = std::min(m.removal_min_mm, d);
      m.removal_max_mm = std::max(m.removal_max_mm, d);
    }
    m.removal_mean_mm = sum / static_cast<double>(res.removal.size());
    m.removal_mean_error_pct = std::fabs(m.removal_mean_mm - m.removal_expected_mm) / m.removal_expected_mm * 100;
    m.removal_mad_pct = mad / static_cast<double>(res.removal.size()) / m.removal_expected_mm * 100;
  }
  (void)t_feed;
  return res;
}

}  // namespace bf::cellsim
