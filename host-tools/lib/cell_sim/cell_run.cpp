#include "host-tools/lib/cell_sim/cell_run.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <random>

#include "firmware/app/cell_loop.hpp"
#include "firmware/control/defaults.hpp"
#include "firmware/params/param_record.hpp"
#include "firmware/runtime/cell_runtime.hpp"
#include "firmware/sensing/gravity_compensation.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "hal/virtual/virtual_clock.hpp"
#include "hal/virtual/virtual_datagram.hpp"
#include "hal/virtual/virtual_param_store.hpp"
#include "hal/virtual/virtual_watchdog.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"
#include "host-tools/lib/cell_sim/cell_world.hpp"
#include "host-tools/lib/cell_sim/pass_program.hpp"
#include "host-tools/lib/params/param_text.hpp"
#include "host-tools/lib/params/sdo_client.hpp"

namespace bf::cellsim {

using fx::q16;
using namespace fx::literals;

namespace {

q16 qd(double v) { return q16::from_double(v); }

// This thread's CPU time: runs in parallel (`sim bench --jobs`) each report their own, where the
// process's (std::clock) would add up every thread's.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}
using Wrench = WrenchD;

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
  std::optional<ActionOutcome> refused;  // the node refused this cycle's program command
};

class Dut {
 public:
  virtual ~Dut() = default;
  virtual CycleOut cycle(const app::Command& cmd, double s_mm, double b_deg) = 0;
  virtual const app::CellConfig& config() const = 0;
  // A scenario's timed write or command, sent before the next cycle (firmware model only: the
  // scenario parser refuses actions for the direct model).
  virtual ActionOutcome send(const ScenarioAction& a) = 0;
};

// The command word of the program's command ("enable", "disable", ...), as `beltforce param cmd` takes it.
const char* command_word(const app::Command& cmd) {
  switch (cmd.kind) {
    case app::CommandKind::Enable: return cmd.value == fx::q16::zero() ? "disable" : "enable";
    case app::CommandKind::Approach: return "approach";
    case app::CommandKind::Retract: return "retract";
    case app::CommandKind::Reset: return "reset";
    case app::CommandKind::Tare: return "tare";
    case app::CommandKind::ForgetPath: return "forget_path";
    default: return nullptr;  // (no command object: the reference is the parameter 0x2200)
  }
}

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
  ActionOutcome send(const ScenarioAction&) override {
    throw ScenarioError("param_write/command need model = firmware (the direct model has no CANopen node)");
  }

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

// The firmware as it runs on a device: runtime::CellRuntime (the composition every board runs)
// with the real ATI driver on a VirtualCanBus talking to the NETCANOEM emulator, its CANopen node
// on the same bus taking the program's commands as SDO writes from a PLC port, exactly as a PLC
// sends them, and the real RSI link on a VirtualDatagramNet answering the KUKA robot emulator of
// the CellWorld; virtual time (main loop every cycle/16, sensor polled at its configured rate).
// The configuration reaches it as a stored record (the node loads it at boot). The real-time mode
// (realtime_cell.cpp) plays the same world against beltforced.
class FirmwareDut final : public Dut {
 public:
  FirmwareDut(const Scenario& sc, const BladeProfile& profile, const app::CellConfig& cfg)
      : sc_(sc), world_(sc, profile), sdo_(plc_link_, params::default_param_set().canopen.node_id) {
    cell_can_ = bus_.attach();
    sensor_can_ = bus_.attach();
    plc_can_ = bus_.attach();
    cell_udp_ = net_.bind(kCell);
    robot_udp_ = net_.bind(kRobot);
    const emulators::AtiEmulatorConfig ecfg{};
    params::ParamSet set = params::default_param_set();
    set.cell = world_.firmware_config(cfg, ecfg);
    set.cell.rsi.robot = kRobot;
    robot_commands_ = sc.commands_from == "robot";
    set.cell.robot_commands_enabled = robot_commands_;  // saved on at commissioning
    std::array<std::uint8_t, params::kMaxRecord> rec{};
    const std::size_t n = params::encode_record(set, 1, std::span<std::uint8_t>(rec));
    (void)store_.save(std::span<const std::uint8_t>(rec.data(), n));
    sensor_ = std::make_unique<emulators::AtiSensorEmulator>(ecfg, [this](double) { return world_.sensor_now(); });
    cell_ = std::make_unique<TheCell>(*cell_can_, *cell_udp_, clock_, store_, wd_);
    (void)cell_->boot();
    // Start-up: the driver's sequence (calibration, matrix, counts) runs before the program.
    for (int i = 0; i < 75; ++i) step_cycle();
    // The PLC starts the node (NMT operational: telemetry flows), as on a cell and in the real-time
    // mode; parameter writes then need the unlock (param_node.hpp), commands do not.
    // With the robot commanding the pass and nothing else scheduled there is no PLC on the bus.
    if (!robot_commands_ || !sc.actions.empty()) {
      sdo_.nmt(0x01);
      cell_->poll_can();
      drain_plc();
    }
  }
  const app::CellConfig& config() const override { return cell_->config(); }
  ProcessModel& process() { return world_.process(); }

  CycleOut cycle(const app::Command& cmd, double s, double b_deg) override {
    CycleOut c;
    const std::uint32_t refused0 = cell_->counters().robot_commands_refused + cell_->counters().robot_commands_malformed;
    const char* robot_word = robot_commands_ ? robot_command(cmd) : nullptr;
    // The PLC's command reaches the node just before this cycle's robot packet.
    if (const char* word = robot_commands_ ? nullptr : command_word(cmd)) {
      const params::host::CommandWrite w = params::host::command_write(word);
      ActionOutcome o = download(w.entry->index, w.entry->sub, params::host::wire_bytes(*w.entry, w.value));
      if (!o.accepted) {
        o.origin = "program";
        o.what = std::string("command ") + word;
        c.refused = o;
      }
    }
    c.f_true = world_.begin_cycle(s, b_deg);
    const auto late0 = world_.robot().counters().late;
    const auto t0 = std::chrono::steady_clock::now();
    step_cycle();
    c.step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    c.out = cell_->last_output();
    c.late = world_.robot().counters().late != late0;
    if (robot_word != nullptr &&
        cell_->counters().robot_commands_refused + cell_->counters().robot_commands_malformed != refused0) {
      ActionOutcome o;
      o.origin = "program";
      o.what = std::string("robot command ") + robot_word;
      o.address = "BfCmd (RSI)";
      o.abort_text = "refused by the coprocessor (fault 210 rsi_command_refused or 209 rsi_bad_command)";
      c.refused = o;
    }
    return c;
  }

  // A parameter write: the unlock (0x2000 "unlk": the node is operational), then the value, both
  // SDO downloads from the PLC's port. A command: its command object alone.
  ActionOutcome send(const ScenarioAction& a) override {
    ActionOutcome o;
    if (a.kind == ScenarioAction::Kind::Write) {
      const params::host::Entry& unlock = params::host::resolve("access.unlock");
      o = download(unlock.index, unlock.sub, params::host::wire_bytes(unlock, params::kUnlockSignature));
      if (!o.accepted) {
        o.what = "unlock before param_write " + a.text;
        return o;
      }
    }
    o = download(a.index, a.sub, a.bytes);
    o.what = (a.kind == ScenarioAction::Kind::Write ? "param_write " : "command ") + a.text;
    return o;
  }

 private:
  using TheCell = runtime::CellRuntime<hal::VirtualCanPort, hal::VirtualDatagramPort, hal::VirtualClock,
                                       hal::VirtualParamStore, hal::VirtualWatchdog>;
  static constexpr hal::Endpoint kRobot{0x0A000002, 49152};  // 10.0.0.2 (in-process, never on a wire)
  static constexpr hal::Endpoint kCell{0x0A000001, 49152};
  static constexpr int kSub = 16;

  // The PLC's side of the bus for the host tool's SDO client: what it sends goes onto the virtual
  // bus and the runtime's main-loop CAN pass takes it at once (virtual time stands still: the
  // transfer happens between two robot packets); waiting for the answer runs that pass again.
  class PlcLink final : public params::host::CanLink {
   public:
    explicit PlcLink(FirmwareDut& d) : d_(d) {}
    void send(const hal::CanFrame& f) override {
      (void)d_.plc_can_->send(f);
      d_.cell_->poll_can();
    }
    bool receive(hal::CanFrame& f, int) override {
      for (int pass = 0; pass < 4; ++pass) {
        if (d_.plc_can_->receive(f) == hal::IoResult::Ok) return true;
        d_.cell_->poll_can();
      }
      return false;  // no answer: the client aborts with 0x05040000 (SDO timeout)
    }
    std::uint64_t now_ms() const override { return d_.clock_.now_ns() / 1'000'000u; }

   private:
    FirmwareDut& d_;
  };

  ActionOutcome download(std::uint16_t index, std::uint8_t sub, const std::vector<std::uint8_t>& bytes) {
    ActionOutcome o;
    o.address = params::host::address(index, sub);
    try {
      sdo_.download(index, sub, bytes);
      o.accepted = true;
    } catch (const params::host::SdoError& e) {
      o.abort_code = static_cast<std::uint32_t>(e.code());
      o.abort_text = params::host::describe(e.code());
    }
    drain_plc();
    return o;
  }

  // The program's command as the shipped KRL example sends it (Code, Fref, then Seq + 1): the
  // approach carries the pass's reference; the cell enables itself with the robot's approach.
  const char* robot_command(const app::Command& cmd) {
    emu::RobotEmulator& robot = world_.robot();
    switch (cmd.kind) {
      case app::CommandKind::Approach: robot.robot_command(1, sc_.f_ref_n); return "approach";
      case app::CommandKind::Retract: robot.robot_command(2); return "retract";
      default: return nullptr;  // enable: part of the robot's approach
    }
  }

  // Telemetry, heartbeats and EMCY the PLC port receives: not needed by the lockstep run (it
  // reads the runtime's outputs directly).
  void drain_plc() {
    hal::CanFrame r;
    while (plc_can_->receive(r) == hal::IoResult::Ok) {
    }
  }

  // One RSI cycle: the robot's packet, the main loop, the reply, the robot's cycle end.
  void step_cycle() {
    emu::RobotEmulator& robot = world_.robot();
    if (robot.running()) {
      const std::string pkt = robot.next_packet();
      // The virtual net routes to a bound port or refuses; a refused packet shows as a late cycle.
      (void)robot_udp_->send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(pkt.data()), pkt.size()), kCell);
    }
    const std::uint64_t sub_ns = static_cast<std::uint64_t>(sc_.cycle_ms) * 1'000'000u / kSub;
    for (int i = 0; i < kSub; ++i) {
      clock_.advance_ns(sub_ns);
      world_.advance(static_cast<double>(sub_ns) * 1e-9);
      sensor_->pump(*sensor_can_, clock_.now_ns());
      cell_->poll();
      drain_plc();
    }
    std::array<std::uint8_t, 2048> buf{};
    hal::Endpoint from{};
    std::int32_t n;
    while ((n = robot_udp_->receive(std::span<std::uint8_t>(buf), from)) > 0)
      robot.on_reply(std::string_view(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n)));
    if (robot.running()) robot.end_cycle();
  }

  Scenario sc_;
  CellWorld world_;
  hal::VirtualClock clock_;
  hal::VirtualCanBus bus_;
  hal::VirtualDatagramNet net_;
  hal::VirtualParamStore store_;
  hal::VirtualWatchdog wd_{clock_};
  hal::VirtualCanPort* cell_can_ = nullptr;
  hal::VirtualCanPort* sensor_can_ = nullptr;
  hal::VirtualCanPort* plc_can_ = nullptr;
  hal::VirtualDatagramPort* cell_udp_ = nullptr;
  hal::VirtualDatagramPort* robot_udp_ = nullptr;
  std::unique_ptr<emulators::AtiSensorEmulator> sensor_;
  std::unique_ptr<TheCell> cell_;
  PlcLink plc_link_{*this};
  params::host::SdoClient sdo_;
  bool robot_commands_ = false;  // the robot emulator commands the pass (Scenario::commands_from)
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

std::string pid_label(double kp, double ki, double kd) {
  char b[96];
  std::snprintf(b, sizeof b, "PID Kp %.4g Ki %.4g Kd %.4g", kp, ki, kd);
  return b;
}

std::vector<ControllerChoice> controllers_of(const Scenario& sc) {
  static const std::map<std::string, std::string> labels{{"dual", "dual fuzzy PID"},
                                                         {"fc1", "fuzzy PID (FC1)"},
                                                         {"traditional", "traditional PID"},
                                                         {"pid_a", "PID A"},
                                                         {"pid_b", "PID B"}};
  std::vector<ControllerChoice> v;
  for (const auto& k : sc.controllers) {
    const std::string label = k == "pid" ? pid_label(sc.pid_kp, sc.pid_ki, sc.pid_kd) : labels.at(k);
    if (sc.speed_gain == "on" || sc.speed_gain == "both") v.push_back({k, label + " + speed gain", true});
    if (sc.speed_gain == "off" || sc.speed_gain == "both") v.push_back({k, label, false});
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
  if (c.key == "pid") cfg.pid = control::fixed_gain_config(qd(sc.pid_kp), qd(sc.pid_ki), qd(sc.pid_kd));
  // A fixed PID is tuned once, for the configured wheel: no stiffness schedule.
  if (c.key == "traditional" || c.key == "pid_a" || c.key == "pid_b" || c.key == "pid") cfg.stiffness.enabled = false;
  cfg.speed_gain.enabled = c.speed_gain;
  cfg.pass_learning.enabled = sc.pass_learning == "on";
  const auto cycle_us = static_cast<std::uint32_t>(sc.cycle_ms * 1000);
  cfg.cycle_us = cfg.pid.tc_us = cfg.speed_gain.tc_us = cycle_us;
  cfg.f_ref_n = qd(sc.f_ref_n);
  cfg.f_ref_ramp_n_per_s = qd(sc.f_ref_ramp_n_s);
  cfg.max_total_mm = qd(sc.max_total_correction_mm);
  // The stiffness the configuration is given: the wheel's own (the old oracle) unless the scenario
  // says what the cell was configured for (one shipped configuration on many wheels).
  cfg.contact_stiffness_n_per_mm = qd(sc.configured_stiffness_n_mm > 0 ? sc.configured_stiffness_n_mm : sc.stiffness_n_mm);
  // The loop the delay-aware margin judges: the scenario's delay and lags, as commissioning measures them.
  cfg.delay_cycles = static_cast<std::uint8_t>(std::clamp(sc.delay_cycles, 0, 8));
  cfg.robot_lag_us = static_cast<std::uint32_t>(std::lround(sc.t_s_ms * 1000));
  cfg.sensing_lag_us = static_cast<std::uint32_t>(std::lround(sc.t_d_ms * 1000));
  return cfg;
}

RunResult run_cell(const Scenario& sc, const BladeProfile& profile, const ControllerChoice& choice,
                   const app::CellConfig* config) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_s();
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
  check_actions_runnable(sc, "the scenario");
  // The passes over the same blade: each a program of its own (enabled once), the device and the
  // world going on; the scenario's actions are timed from the first pass's start.
  std::size_t next_action = 0;
  double t0 = 0;
  for (int pass = 0; pass < sc.passes; ++pass) {
    // What a pass measures starts afresh; the actions and the per-pass RMS run on.
    res.metrics = RunMetrics{};
    res.trace.clear();
    process->clear_removal();
    PassProgram program(sc, profile, res, pass == 0);
    while (!program.done()) {
      const app::Command cmd = program.command();
      // The scenario's writes and commands due by now (a 1 us tolerance: t sums 4 ms steps) go out
      // just before this cycle's robot packet; the program's own command of the cycle follows them.
      while (next_action < sc.actions.size() && sc.actions[next_action].t_s <= t0 + program.t() + 1e-6) {
        const ScenarioAction& a = sc.actions[next_action++];
        ActionOutcome o = dut->send(a);
        o.t_s = t0 + program.t();
        o.origin = a.origin;
        res.actions.push_back(std::move(o));
      }
      const CycleOut c = dut->cycle(cmd, program.s_mm(), program.b_deg());
      if (c.refused) {
        res.actions.push_back(*c.refused);
        res.actions.back().t_s = t0 + program.t();
      }
      CycleObservation o = observe(c.out);
      o.f_true = c.f_true;
      o.late = c.late;
      o.step_us = c.step_us;
      program.record(o, *process);
    }
    t0 += program.t();
    program.finish(*process);
    res.pass_rms.push_back(res.metrics.rms_error);
    if (!res.metrics.completed || res.metrics.fault_count > 0) break;  // a failed pass ends the run
  }
  RunMetrics& m = res.metrics;
  m.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  m.cpu_s = thread_cpu_s() - cpu0;
  return res;
}

}  // namespace bf::cellsim
