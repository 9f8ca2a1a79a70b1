#include "host-tools/lib/cell_sim/cell_run.hpp"

#include <Eigen/Dense>
#include <chrono>
#include <ctime>
#include <cmath>
#include <map>
#include <memory>
#include <random>

#include "firmware/app/cell.hpp"
#include "firmware/app/cell_loop.hpp"
#include "firmware/control/defaults.hpp"
#include "firmware/sensing/gravity_compensation.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "hal/virtual/virtual_clock.hpp"
#include "hal/virtual/virtual_datagram.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"

namespace bf::cellsim {

using fx::q16;
using namespace fx::literals;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.80665;
using Wrench = std::array<double, 6>;

// KUKA R(A, B, C) = Rz(A) Ry(B) Rx(C), double (the sensor model's own, independent of firmware/).
Eigen::Matrix3d kuka_rot(double a_deg, double b_deg, double c_deg) {
  const double a = a_deg * kPi / 180, b = b_deg * kPi / 180, c = c_deg * kPi / 180;
  return (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(c, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

q16 qd(double v) { return q16::from_double(v); }

// The tool as it really is (what the sensor model uses).
struct ToolTruth {
  double weight_n = 0;
  Eigen::Vector3d cog_mm{0.0, 0.0, 95.0};       // blade holder + blade, sensor frame
  Eigen::Vector3d contact_mm{0.0, 0.0, 180.0};  // where the belt touches the blade, sensor frame
  Eigen::Matrix<double, 6, 1> zero;             // zero drift + preload
};

ToolTruth make_tool(const Scenario& sc) {
  ToolTruth tool;
  tool.weight_n = sc.tool_mass_kg * kG;
  tool.zero << 1.8, -2.4, 3.1, 0.06, -0.04, 0.02;
  return tool;
}

// The firmware's gravity parameters: the tool as identified on site (extra_zero: what else the
// identification sees as zero drift, e.g. the emulated gage bridge's offsets). The identification's
// residual (the paper's Fig. 2 mean) shows as an offset of the normal force at rest; the sensor's
// Z points into the belt in the grinding poses used here, hence the sign.
void configure_identified(sensing::GravityConfig& g, const ToolTruth& tool, const Scenario& sc, const Wrench& extra_zero) {
  g.weight_n = qd(tool.weight_n);
  g.cog_mm = {qd(tool.cog_mm.x()), qd(tool.cog_mm.y()), qd(tool.cog_mm.z())};
  for (std::size_t i = 0; i < 6; ++i) g.zero[i] = qd(tool.zero(static_cast<int>(i)) + extra_zero[i]);
  g.zero[2] = g.zero[2] + qd(sc.residual_mean_n);
}

// Sensor-frame wrench: contact (belt frame: normal `f_normal_seen` out of the belt, drag `f_drag`
// against the feed; torque about the contact point) + tool gravity + zero drift + white noise, for
// the flange orientation (A, B, C) with the sensor = flange and the belt frame = base.
template <class Rng>
Wrench sensor_wrench(const ToolTruth& tool, const Scenario& sc, double a_deg, double b_deg, double c_deg,
                     double f_normal_seen, double f_drag, Rng& rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Matrix3d r_s = kuka_rot(a_deg, b_deg, c_deg);
  const Eigen::Vector3d f_sensor = r_s.transpose() * Eigen::Vector3d(-f_drag, 0.0, f_normal_seen);
  const Eigen::Vector3d t_sensor = tool.contact_mm.cross(f_sensor) / 1000.0;
  const Eigen::Vector3d g_sensor = r_s.transpose() * Eigen::Vector3d(0, 0, -tool.weight_n);
  const Eigen::Vector3d tg_sensor = tool.cog_mm.cross(g_sensor) / 1000.0;
  Wrench w{};
  for (int i = 0; i < 3; ++i) {
    w[static_cast<std::size_t>(i)] = f_sensor(i) + g_sensor(i) + tool.zero(i) + sc.sensor_noise_n * noise(rng);
    w[static_cast<std::size_t>(i + 3)] = t_sensor(i) + tg_sensor(i) + tool.zero(i + 3) + sc.sensor_noise_n * 0.002 * noise(rng);
  }
  return w;
}

Wrench6 to_q16(const Wrench& w) {
  Wrench6 r;
  for (std::size_t i = 0; i < 6; ++i) r[i] = qd(w[i]);
  return r;
}

// What one device-under-test cycle tells the run: the firmware's outputs and the physics.
struct CycleOut {
  app::CellOutputs out;
  double f_true = 0;   // contact force incl. the process fluctuation, N
  double step_us = 0;  // host time of the firmware's work this cycle
  bool late = false;   // the robot counted this cycle's reply late
};

// The physics both devices share: contact at the robot's position, grinding fluctuation, the
// sensing lag (T_d) and the compensation residual of what the sensor reports.
class Physics {
 public:
  Physics(const Scenario& sc, const BladeProfile& profile)
      : sc_(sc), process_(sc, profile), residual_(sc.seed * 7919 + 4, sc.residual_std_n, 0.5, sc.cycle_ms / 1000.0) {}
  ProcessModel& process() { return process_; }
  // Advances the sensing lag by dt with the robot at penetration coordinate `pen_mm` (+ into the
  // belt, 0 = nominal surface) at path position s.
  void integrate(double pen_mm, double s_mm, double dt) {
    if (s_mm != cached_s_) {  // the path position changes once per cycle, the sub-steps reuse it
      cached_s_ = s_mm;
      offset_mm_ = process_.surface_offset_mm(s_mm);
      k_n_mm_ = process_.contact_stiffness_n_mm(s_mm);
    }
    const double pen = pen_mm + offset_mm_;
    f_contact_ = pen > 0 ? k_n_mm_ * pen : 0.0;
    const double a = sc_.t_d_ms > 0 ? std::exp(-dt / (sc_.t_d_ms / 1000.0)) : 0.0;
    f_sensed_ = a * f_sensed_ + (1 - a) * f_contact_;
  }
  // Once per control cycle: the true force with the process fluctuation, and the residual's step.
  double true_force_this_cycle() {
    residual_now_ = residual_.next();
    return f_contact_ > 0 ? std::max(0.0, f_contact_ + process_.process_noise_n()) : 0.0;
  }
  double sensed_normal() const { return f_sensed_ + residual_now_; }
  double sensed_drag() const { return 0.4 * f_sensed_; }

 private:
  Scenario sc_;
  ProcessModel process_;
  ColouredNoise residual_;
  double f_contact_ = 0, f_sensed_ = 0, residual_now_ = 0;
  double cached_s_ = -1e300, offset_mm_ = 0, k_n_mm_ = 0;
};

class Dut {
 public:
  virtual ~Dut() = default;
  virtual CycleOut cycle(const app::Command& cmd, double s_mm, double b_deg) = 0;
  virtual const app::CellConfig& config() const = 0;
};

// The cell loop and the compensation called directly, with a robot model of its own: one cycle
// of transport delay, a first-order position loop T_s. No CAN, no RSI text.
class DirectDut final : public Dut {
 public:
  DirectDut(const Scenario& sc, const BladeProfile& profile, const app::CellConfig& cfg)
      : sc_(sc), physics_(sc, profile), tool_(make_tool(sc)), cfg_(cfg), rng_(sc.seed * 104729) {
    configure_identified(cfg_.gravity, tool_, sc, Wrench{});
    model_ = app::prepare(cfg_);
    app::init(cfg_, st_);
    pipeline_.assign(static_cast<std::size_t>(sc.delay_cycles), 0.0);
    z_cmd_ = z_ = sc.approach_gap_mm;  // + = away from the belt; 0 touches the nominal surface
  }
  ProcessModel& process() { return physics_.process(); }
  const app::CellConfig& config() const override { return cfg_; }

  CycleOut cycle(const app::Command& cmd, double s, double b_deg) override {
    CycleOut c;
    c.f_true = physics_.true_force_this_cycle();
    const Wrench w = sensor_wrench(tool_, sc_, 0.0, b_deg, 180.0, physics_.sensed_normal(), physics_.sensed_drag(), rng_);
    const Pose6 pose{qd(s), 0_q16, qd(z_), 0_q16, qd(b_deg), 180_q16};
    app::CellInputs in;
    in.force.belt = sensing::compensate(cfg_.gravity, to_q16(w), pose);
    in.force.health.valid = true;
    in.force.health.age_us = 500;
    in.robot_pose = pose;
    in.robot_delay_present = true;
    in.command = cmd;
    const auto t0 = std::chrono::steady_clock::now();
    c.out = app::step(cfg_, model_, st_, in);
    c.step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();

    double applied = c.out.rkorr.z.to_double();
    if (!pipeline_.empty()) {
      pipeline_.push_back(applied);
      applied = pipeline_.front();
      pipeline_.erase(pipeline_.begin());
    }
    z_cmd_ += applied;
    const double dt = sc_.cycle_ms / 1000.0, h = dt / kSub;
    const double a_s = sc_.t_s_ms > 0 ? std::exp(-h / (sc_.t_s_ms / 1000.0)) : 0.0;
    for (int i = 0; i < kSub; ++i) {
      z_ = a_s * z_ + (1 - a_s) * z_cmd_;
      physics_.integrate(-z_, s, h);
    }
    return c;
  }

 private:
  static constexpr int kSub = 10;
  Scenario sc_;
  Physics physics_;
  ToolTruth tool_;
  app::CellConfig cfg_;
  app::CellModel model_{};
  app::CellLoopState st_{};
  std::mt19937_64 rng_;
  std::vector<double> pipeline_;
  double z_cmd_ = 0, z_ = 0;
};

// The firmware as it runs on a device: app::Cell with the real ATI driver on a VirtualCanBus
// talking to the NETCANOEM emulator, the real RSI link on a VirtualDatagramNet answering the KUKA
// robot emulator, virtual time (main loop every 0.25 ms, sensor polled at its configured rate).
class FirmwareDut final : public Dut {
 public:
  FirmwareDut(const Scenario& sc, const BladeProfile& profile, const app::CellConfig& cfg)
      : sc_(sc), physics_(sc, profile), tool_(make_tool(sc)), cfg_(cfg), rng_(sc.seed * 104729), robot_(robot_config(sc)) {
    cell_can_ = bus_.attach();
    sensor_can_ = bus_.attach();
    cell_udp_ = net_.bind(kCell);
    robot_udp_ = net_.bind(kRobot);
    cfg_.rsi.robot = kRobot;
    // The emulated gage bridge's zero offsets are part of what on-site identification calls zero drift.
    const emulators::AtiEmulatorConfig ecfg{};
    const auto m = emulators::mini45_matrix();
    Wrench offset{};
    for (std::size_t i = 0; i < 6; ++i)
      for (std::size_t j = 0; j < 6; ++j) offset[i] += static_cast<double>(m[i][j]) * ecfg.gage_offset[j] / 1e6;
    configure_identified(cfg_.gravity, tool_, sc, offset);
    sensor_ = std::make_unique<emulators::AtiSensorEmulator>(ecfg, [this](double) {
      const auto& p = robot_.actual();
      return sensor_wrench(tool_, sc_, p[3], p[4], p[5], physics_.sensed_normal(), physics_.sensed_drag(), rng_);
    });
    cell_ = std::make_unique<TheCell>(*cell_can_, *cell_udp_, clock_, cfg_);
    cell_->start();
    // Start-up: the driver's sequence (calibration, matrix, counts) runs before the program.
    for (int i = 0; i < 75; ++i) step_cycle(0.0);
  }
  const app::CellConfig& config() const override { return cfg_; }
  ProcessModel& process() { return physics_.process(); }

  CycleOut cycle(const app::Command& cmd, double s, double b_deg) override {
    CycleOut c;
    if (cmd.kind != app::CommandKind::None) cell_->command(cmd);
    // The program's pass: along X by s, tilting B with the profile's slope (the orientation the
    // sensor then has is what RIst reports, so gravity compensation sees it change).
    robot_.set_path_offset({s, 0.0, 0.0, 0.0, b_deg - sc_.presentation_b_deg, 0.0});
    c.f_true = physics_.true_force_this_cycle();
    const auto late0 = robot_.counters().late;
    const auto t0 = std::chrono::steady_clock::now();
    step_cycle(s);
    c.step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    c.out = cell_->last_output();
    c.late = robot_.counters().late != late0;
    return c;
  }

 private:
  using TheCell = app::Cell<hal::VirtualCanPort, hal::VirtualDatagramPort, hal::VirtualClock>;
  static constexpr hal::Endpoint kRobot{0x0A000002, 49152};  // 10.0.0.2 (in-process, never on a wire)
  static constexpr hal::Endpoint kCell{0x0A000001, 49152};
  static constexpr int kSub = 16;

  static emu::RobotEmulatorConfig robot_config(const Scenario& sc) {
    emu::RobotEmulatorConfig r;
    r.cycle_s = sc.cycle_ms / 1000.0;
    r.t_pos_s = sc.t_s_ms / 1000.0;
    r.poscorr_mm = sc.max_total_correction_mm;
    // Blade 'approach_gap_mm' above the belt (Z_T = +Z of base), tool presented at B, facing down.
    r.start_pose = {500.0, 0.0, kSurfaceZ + sc.approach_gap_mm, 0.0, sc.presentation_b_deg, 180.0};
    return r;
  }

  // One RSI cycle: the robot's packet, the main loop, the reply, the robot's cycle end.
  void step_cycle(double s) {
    if (robot_.running()) {
      const std::string pkt = robot_.next_packet();
      robot_udp_->send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(pkt.data()), pkt.size()), kCell);
    }
    const std::uint64_t sub_ns = static_cast<std::uint64_t>(sc_.cycle_ms) * 1'000'000u / kSub;
    for (int i = 0; i < kSub; ++i) {
      clock_.advance_ns(sub_ns);
      physics_.integrate(kSurfaceZ - robot_.actual()[2], s, static_cast<double>(sub_ns) * 1e-9);
      sensor_->pump(*sensor_can_, clock_.now_ns());
      cell_->poll();
      cell_->on_datagram();
    }
    std::array<std::uint8_t, 2048> buf{};
    hal::Endpoint from{};
    std::int32_t n;
    while ((n = robot_udp_->receive(std::span<std::uint8_t>(buf), from)) > 0)
      robot_.on_reply(std::string_view(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n)));
    if (robot_.running()) robot_.end_cycle();
  }

  static constexpr double kSurfaceZ = 800.0;
  Scenario sc_;
  Physics physics_;
  ToolTruth tool_;
  app::CellConfig cfg_;
  std::mt19937_64 rng_;
  hal::VirtualClock clock_;
  hal::VirtualCanBus bus_;
  hal::VirtualDatagramNet net_;
  hal::VirtualCanPort* cell_can_ = nullptr;
  hal::VirtualCanPort* sensor_can_ = nullptr;
  hal::VirtualDatagramPort* cell_udp_ = nullptr;
  hal::VirtualDatagramPort* robot_udp_ = nullptr;
  emu::RobotEmulator robot_;
  std::unique_ptr<emulators::AtiSensorEmulator> sensor_;
  std::unique_ptr<TheCell> cell_;
};

}  // namespace

std::pair<double, double> rest_residual(const Scenario& sc, int samples, double range_deg) {
  const ToolTruth tool = make_tool(sc);
  sensing::GravityConfig g{};
  configure_identified(g, tool, sc, Wrench{});
  std::mt19937_64 rng(sc.seed * 31 + 7);
  std::uniform_real_distribution<double> u(-range_deg, range_deg);
  ColouredNoise residual(sc.seed * 7919 + 4, sc.residual_std_n, 0.5, sc.cycle_ms / 1000.0);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < samples; ++i) {
    const double a = u(rng), b = sc.presentation_b_deg + u(rng), c = 180.0 + u(rng);
    const Wrench w = sensor_wrench(tool, sc, a, b, c, residual.next(), 0.0, rng);
    const Pose6 pose{0_q16, 0_q16, 0_q16, qd(a), qd(b), qd(c)};
    const double f = sensing::compensate(g, to_q16(w), pose)[2].to_double();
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
  const std::clock_t cpu0 = std::clock();
  RunResult res;
  res.controller = choice;
  const app::CellConfig base = config ? *config : cell_config_for(sc, choice);
  std::unique_ptr<Dut> dut;
  ProcessModel* process = nullptr;
  if (sc.model == "direct") {
    auto d = std::make_unique<DirectDut>(sc, profile, base);
    process = &d->process();
    dut = std::move(d);
  } else {
    auto d = std::make_unique<FirmwareDut>(sc, profile, base);
    process = &d->process();
    dut = std::move(d);
  }
  const double dt = sc.cycle_ms / 1000.0;

  // --- the robot program: enable, approach, dwell in contact, feed along the profile, retract ---
  enum class Phase { Start, Approaching, Dwell, Feed, Retracting, Done } phase = Phase::Start;
  double s = 0.0, t = 0.0, t_contact = -1, peak_before_feed = 0, settle_candidate = -1, sum_sq = 0;
  const double t_max = 8.0 + profile.length_mm() / sc.feed_speed_mm_s + sc.dwell_s;
  int n_feed = 0;
  bool first_feed = true;
  RunMetrics& m = res.metrics;
  m.band_min = m.true_min = 1e9;
  m.band_max = m.true_max = -1e9;

  while (t < t_max && phase != Phase::Done) {
    app::Command cmd{};
    if (phase == Phase::Start && t == 0.0) cmd = {app::CommandKind::Enable, q16::one()};
    if (phase == Phase::Start && t >= 0.05) {
      cmd = {app::CommandKind::Approach, {}};
      phase = Phase::Approaching;
    }
    if (phase == Phase::Feed && s >= profile.length_mm()) {
      cmd = {app::CommandKind::Retract, {}};
      phase = Phase::Retracting;
    }
    const double b_deg = sc.presentation_b_deg + profile.at(s).normal_deg;
    const CycleOut c = dut->cycle(cmd, s, b_deg);
    const app::CellOutputs& out = c.out;
    m.max_step_us = std::max(m.max_step_us, c.step_us);
    if (c.late) ++m.late_packets;
    if (out.fault != Fault::None) {
      ++m.fault_count;
      if (m.first_fault == "none") {
        const auto* info = fault_info(out.fault);
        m.first_fault = info ? std::string(info->name) : std::to_string(static_cast<int>(out.fault));
      }
    }

    if (phase == Phase::Approaching && out.state == app::CellState::Force) {
      phase = Phase::Dwell;
      t_contact = t;
    }
    if (phase == Phase::Dwell) {
      peak_before_feed = std::max(peak_before_feed, c.f_true);
      if (t - t_contact >= sc.f_ref_n / sc.f_ref_ramp_n_s + sc.dwell_s) phase = Phase::Feed;
    }
    if (phase == Phase::Retracting && out.state == app::CellState::Idle) {
      phase = Phase::Done;
      m.completed = true;
    }
    if (out.state == app::CellState::Fault && phase != Phase::Done) phase = Phase::Retracting;

    const double f_meas = out.f_normal_n.to_double();
    if (t_contact >= 0 && phase != Phase::Approaching) {
      if (std::fabs(f_meas - sc.f_ref_n) > 0.05 * sc.f_ref_n) settle_candidate = -1;
      else if (settle_candidate < 0) settle_candidate = t;
    }
    if (phase == Phase::Feed) {
      if (first_feed) {
        m.settle_s = settle_candidate >= 0 ? settle_candidate - t_contact : -1;
        first_feed = false;
      }
      process->add_removal_sample(s, c.f_true, dt);
      const double e = f_meas - sc.f_ref_n;
      sum_sq += e * e;
      ++n_feed;
      m.max_abs_error = std::max(m.max_abs_error, std::fabs(e));
      m.band_min = std::min(m.band_min, f_meas);
      m.band_max = std::max(m.band_max, f_meas);
      m.true_min = std::min(m.true_min, c.f_true);
      m.true_max = std::max(m.true_max, c.f_true);
      s += sc.feed_speed_mm_s * dt;
    }
    res.trace.push_back({t, s, static_cast<int>(out.state), out.f_ref_now_n.to_double(), f_meas, c.f_true,
                         out.step_belt_mm.to_double(), out.u_limit_mm.to_double(), out.pid.gains.kp.to_double(),
                         out.pid.gains.ki.to_double(), out.pid.gains.kd.to_double(), out.pid.dkp.to_double(),
                         out.pid.dki.to_double(), out.pid.dkd.to_double(), out.pid.lambda_p.to_double(),
                         out.pid.lambda_d.to_double(), out.pid.fc2_on ? 1 : 0, static_cast<int>(out.fault)});
    t += dt;
  }

  m.sim_s = t;
  m.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  m.cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  m.overshoot_pct = std::max(0.0, (peak_before_feed - sc.f_ref_n) / sc.f_ref_n * 100.0);
  if (n_feed > 0) m.rms_error = std::sqrt(sum_sq / n_feed);
  // Removal along the pass, leaving out one contact length at each end (entry/exit of the patch).
  res.removal = process->removal_profile(sc.contact_length_mm, profile.length_mm() - sc.contact_length_mm, 0.1);
  m.removal_expected_mm = process->expected_removal_mm();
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
  return res;
}

}  // namespace bf::cellsim
