#include "host-tools/lib/cell_sim/realtime_cell.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <deque>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <type_traits>

#include "firmware/app/cell_config_check.hpp"
#include "firmware/params/param_node.hpp"
#include "firmware/params/param_record.hpp"
#include "firmware/params/param_set.hpp"
#include "hal/linux/file_param_store.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/socketcan_port.hpp"
#include "hal/linux/udp_link.hpp"
#include "host-tools/lib/can_tunnel/udp_can_port.hpp"
#include "host-tools/lib/cell_sim/cell_world.hpp"
#include "host-tools/lib/cell_sim/child_process.hpp"
#include "host-tools/lib/cell_sim/pass_program.hpp"
#include "host-tools/lib/cell_sim/report.hpp"
#include "host-tools/lib/params/sdo_client.hpp"
#include "host-tools/lib/params/sdo_configure.hpp"
#include "host-tools/lib/params/udp_can_link.hpp"

namespace bf::cellsim {

namespace {

constexpr std::uint32_t kLoopback = 0x7F000001;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The fields the controller choice and the scenario set must survive the parameter record: a
// table that cannot carry one of them would make the real-time run a different cell.
void check_round_trip(const app::CellConfig& want, const app::CellConfig& got) {
  auto same = [](fx::q16 a, fx::q16 b) { return a.raw() == b.raw(); };
  bool ok = want.pid.mode == got.pid.mode && same(want.pid.base.kp, got.pid.base.kp) && same(want.pid.base.ki, got.pid.base.ki) &&
            same(want.pid.base.kd, got.pid.base.kd) && want.speed_gain.enabled == got.speed_gain.enabled &&
            want.cycle_us == got.cycle_us && same(want.f_ref_n, got.f_ref_n) &&
            same(want.f_ref_ramp_n_per_s, got.f_ref_ramp_n_per_s) && same(want.max_total_mm, got.max_total_mm) &&
            same(want.contact_stiffness_n_per_mm, got.contact_stiffness_n_per_mm) &&
            same(want.gravity.weight_n, got.gravity.weight_n);
  for (std::size_t i = 0; i < 6; ++i) ok = ok && same(want.gravity.zero[i], got.gravity.zero[i]);
  if (!ok) throw RealtimeError("the parameter record does not carry this cell configuration unchanged");
}

void write_param_record(const params::ParamSet& ps, const std::string& path) {
  std::vector<std::uint8_t> rec(params::kMaxRecord);
  const std::size_t n = params::encode_record(ps, 1, rec);
  if (n == 0) throw RealtimeError("cannot encode the parameter record");
  params::ParamSet back = params::default_param_set();
  const params::LoadResult lr = params::decode_record(std::span<const std::uint8_t>(rec.data(), n), back);
  if (lr.status != params::RecordStatus::Ok) throw RealtimeError("the parameter record does not decode");
  check_round_trip(ps.cell, back.cell);
  hal::FileParamStore store(path);
  if (store.save(std::span<const std::uint8_t>(rec.data(), n)) != hal::IoResult::Ok)
    throw RealtimeError("cannot write " + path + ": " + store.error());
}

std::uint16_t free_udp_port() {
  hal::UdpLink probe;
  if (!probe.open(hal::Endpoint{kLoopback, 0})) throw RealtimeError("no UDP port on 127.0.0.1: " + probe.error());
  return probe.local().port;
}

std::int32_t le32(const std::array<std::uint8_t, 8>& d, std::size_t at) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(d[at]) | static_cast<std::uint32_t>(d[at + 1]) << 8 |
                                   static_cast<std::uint32_t>(d[at + 2]) << 16 | static_cast<std::uint32_t>(d[at + 3]) << 24);
}
unsigned le16(const std::array<std::uint8_t, 8>& d, std::size_t at) { return d[at] | static_cast<unsigned>(d[at + 1]) << 8; }

// What the PLC knows about the coprocessor: its CAN telemetry.
struct Telemetry {
  app::CellState state = app::CellState::Idle;
  unsigned latched = 0;
  double force_n = 0, correction_mm = 0;
  Fault new_fault = Fault::None;  // first EMCY since the last cycle
};

hal::CanFrame sdo_write_u8(std::uint8_t node, std::uint16_t index, std::uint8_t value) {
  hal::CanFrame f;
  f.id = 0x600u + node;
  f.dlc = 8;
  f.data = {0x2F, static_cast<std::uint8_t>(index & 0xFF), static_cast<std::uint8_t>(index >> 8), 0, value, 0, 0, 0};
  return f;
}

hal::CanFrame sdo_write_u32(std::uint8_t node, std::uint16_t index, std::uint32_t v) {
  hal::CanFrame f;
  f.id = 0x600u + node;
  f.dlc = 8;
  f.data = {0x23, static_cast<std::uint8_t>(index & 0xFF), static_cast<std::uint8_t>(index >> 8), 0, static_cast<std::uint8_t>(v),
            static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)};
  return f;
}

hal::CanFrame sdo_upload(std::uint8_t node, std::uint16_t index) {
  hal::CanFrame f;
  f.id = 0x600u + node;
  f.dlc = 8;
  f.data = {0x40, static_cast<std::uint8_t>(index & 0xFF), static_cast<std::uint8_t>(index >> 8), 0, 0, 0, 0, 0};
  return f;
}

// The frame a SocketCAN controller driver sends its sockets when the controller goes bus-off
// (can_bus_off() in the kernel: CAN_ERR_FLAG | CAN_ERR_BUSOFF). On vcan every socket on the
// interface receives what one writes, so the cell's socket sees the report a real controller gives.
void inject_bus_off(const std::string& ifname) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) throw RealtimeError("can-bus-off: no CAN_RAW socket");
  sockaddr_can a{};
  a.can_family = AF_CAN;
  a.can_ifindex = static_cast<int>(if_nametoindex(ifname.c_str()));
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  f.can_dlc = CAN_ERR_DLC;
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 && ::write(fd, &f, sizeof f) == static_cast<ssize_t>(sizeof f);
  ::close(fd);
  if (!ok) throw RealtimeError("can-bus-off: the error frame could not be written on " + ifname);
}

std::string_view step_name(const std::string& kind) {
  for (const auto& [k, name] : kFaultSteps)
    if (k == kind) return name;
  return "?";
}

// What the scripted fault does, as the PLC and the robot see it (docs/fault-sequence.md).
struct FaultWatch {
  bool fault_seen = false;  // FAULT in TPDO2 after the injection
  unsigned code = 0;        // latched then
  double z_at_fault = 0, correction_at_fault = 0;
  // refused-write: read 0x2204, unlock, write 3 N, read 0x2204 again
  int phase = 0;  // 0 idle, 1..4 waiting for an answer, 5 done
  bool has_reply = false;
  hal::CanFrame reply;
  std::int32_t before = 0, after = 0;
  std::uint32_t abort = 0xFFFFFFFF;
  app::CellState state_at_write = app::CellState::Idle, state_at_done = app::CellState::Idle;
  bool faulted_after_write = false;
  // A PLC resends a request whose answer did not come (a frame lost on the tunnel), as it does for
  // its commands: after 0.3 s, at most 3 times (the four requests are idempotent).
  hal::CanFrame request{};
  double sent_at_s = 0;
  int tries = 0;
};

std::uint16_t command_index(app::CommandKind k) {
  switch (k) {
    case app::CommandKind::Enable: return 0x2010;
    case app::CommandKind::Approach: return 0x2011;
    case app::CommandKind::Retract: return 0x2012;
    case app::CommandKind::Reset: return 0x2013;
    case app::CommandKind::Tare: return 0x2014;
    case app::CommandKind::ForgetPath: return 0x2015;
    default: return 0;
  }
}

// The last value of `key=` in `text` (beltforced's final report), or 0.
unsigned last_uint(const std::string& text, const std::string& key) {
  const auto at = text.rfind(key + "=");
  return at == std::string::npos ? 0u : static_cast<unsigned>(std::strtoul(text.c_str() + at + key.size() + 1, nullptr, 10));
}
std::string last_word(const std::string& text, const std::string& key) {
  const auto at = text.rfind(key);
  if (at == std::string::npos) return "?";
  const auto b = at + key.size();
  return text.substr(b, text.find_first_of(" ;\n", b) - b);
}

void set_fifo(int prio) {
  if (prio <= 0) return;
  sched_param sp{};
  sp.sched_priority = prio;
  (void)pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);  // silently not permitted on a desk
}

// How long this machine stopped running us: a thread at SCHED_FIFO 98 (where permitted; 99 is
// left to the test harness's guard, tests/vm/vm_guard.cpp) sleeps 2 ms at a time and records how much later it woke. On an emulated machine
// (TCG, a loaded host) the whole guest stalls now and then for tens or hundreds of ms; a run with
// such stalls says how slow the emulator was, not how the cell works (tests retry it).
class StallWatch {
 public:
  explicit StallWatch(RealtimeFacts& f) : facts_(f) {
    thread_ = std::thread([this] {
      set_fifo(98);
      const hal::MonotonicClock clock;
      std::uint64_t expect = clock.now_ns() + kPeriodNs;
      while (!stop_.load()) {
        const timespec ts{static_cast<time_t>(expect / 1'000'000'000u), static_cast<long>(expect % 1'000'000'000u)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
        const std::uint64_t now = clock.now_ns();
        const double late_ms = now > expect ? static_cast<double>(now - expect) * 1e-6 : 0.0;
        if (late_ms > max_ms_) max_ms_ = late_ms;
        if (late_ms > 20.0) ++over_20ms_;
        expect = now + kPeriodNs;
      }
    });
  }
  ~StallWatch() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    facts_.max_stall_ms = max_ms_;
    facts_.stalls_over_20ms = over_20ms_;
  }
  StallWatch(const StallWatch&) = delete;
  StallWatch& operator=(const StallWatch&) = delete;

 private:
  static constexpr std::uint64_t kPeriodNs = 2'000'000;  // 500 wake-ups a second: cheap even under TCG
  RealtimeFacts& facts_;
  std::atomic<bool> stop_{false};
  double max_ms_ = 0;
  unsigned over_20ms_ = 0;
  std::thread thread_;
};

bool is_udp_spec(const std::string& s) { return s.rfind("udp:", 0) == 0; }

hal::Endpoint parse_endpoint(const std::string& text) {
  const auto colon = text.rfind(':');
  unsigned a = 0, b = 0, c = 0, d = 0, port = 0;
  char tail = 0;
  if (colon == std::string::npos ||
      std::sscanf(text.c_str(), "%u.%u.%u.%u:%u%c", &a, &b, &c, &d, &port, &tail) != 5 || a > 255 || b > 255 || c > 255 ||
      d > 255 || port == 0 || port > 65535)
    throw RealtimeError("'" + text + "': expected IPV4:PORT");
  return hal::Endpoint{a << 24 | b << 16 | c << 8 | d, static_cast<std::uint16_t>(port)};
}

// Port: hal::SocketCanPort (a CAN interface) or cantunnel_host::UdpCanPort (udp:HOST:PORT, a
// `beltforce can-bridge` in front of the emulated MCU); both have the same calls.
template <class Port>
RunResult run_with(const Scenario& sc, const BladeProfile& profile, const ControllerChoice& choice, const RealtimeOptions& o,
                   RealtimeFacts& facts) {
  const auto wall0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  RunResult res;
  res.controller = choice;
  res.mode = "realtime";
  facts = RealtimeFacts{};
  facts.relaxed_limits = o.relaxed_limits;

  // The robot as shipped (docs/robot-config): HOLDON=0, a late cycle holds instead of repeating
  // the last increment; RSI's Timeout of 100 late cycles, or practically none on an emulated
  // machine, where 4 ms cycles are late by the hundred (the count is reported either way).
  emu::RobotEmulatorConfig robot_cfg = CellWorld::robot_config(sc);
  robot_cfg.holdon = false;
  if (o.relaxed_limits) robot_cfg.timeout = 1'000'000;
  // The emulated MCU's fault runs retract to the cell's correction envelope (max_total_mm); with
  // the robot's POSCORR limit at the same 5 mm either could trip first, and when the robot's did,
  // it stopped sending with the cell still retracting (a PLC reset then stays refused until packets
  // come back). The robot's limit is the outer one here, 0.5 mm beyond the cell's.
  if (o.no_spawn) robot_cfg.poscorr_mm = sc.max_total_correction_mm + 0.5;
  CellWorld world(sc, profile, &robot_cfg);
  emulators::AtiEmulatorConfig ecfg;
  // vcan has no bus time: answer as soon as the request is read. Over the CAN tunnel, keep the bus
  // timing (as `beltforce sim sensor` does): a multi-frame answer sent back to back in one burst
  // made the emulated board's ATI start-up fail again and again (fault 106, measured: 27 failures
  // in 15 s, vs start-up within ~2 s with the frames spaced as on a 1 Mbit/s bus).
  const bool tunnel = std::is_same_v<Port, cantunnel_host::UdpCanPort>;
  ecfg.model_bus_timing = tunnel;
  if (!tunnel) ecfg.turnaround_ns = 0;

  // --- beltforced's configuration: the lockstep cell's, as a parameter record ---
  params::ParamSet ps = params::default_param_set();
  ps.cell = world.firmware_config(cell_config_for(sc, choice), ecfg);
  ps.canopen.tpdo1_period_ms = ps.canopen.tpdo2_period_ms = static_cast<std::uint16_t>(sc.cycle_ms);
  const bool robot_commands = sc.commands_from == "robot";  // the robot emulator sends the program's commands
  ps.cell.robot_commands_enabled = robot_commands;
  if (o.relaxed_limits) {
    ps.cell.force_max_age_us = 200'000;
    ps.cell.sensor_timeout_us = 500'000;
    ps.cell.rsi_missing_limit_cycles = 100;
    ps.cell.step_budget_us = 100'000;
    ps.cell.rsi_late_limit = 1000;
    if (o.no_spawn) ps.cell.ati.response_timeout_ns = 50'000'000;  // beltforced's --sensor-timeout-ms 50, as a row
  }
  if (const Fault f = app::validate(ps.cell); f != Fault::None)
    throw RealtimeError("the cell configuration is invalid (fault " + std::to_string(static_cast<int>(f)) + ")");
  const std::uint8_t node = ps.canopen.node_id;
  const std::string key = run_key(choice);
  const std::string param_path = o.work_dir + "/beltforced-params-" + key + ".bin";
  if (!o.no_spawn) write_param_record(ps, param_path);

  // --- the bus: the sensor's socket and the PLC's ---
  Port sensor_can, plc;
  if (!sensor_can.open(o.can_interface)) throw RealtimeError("CAN " + o.can_interface + ": " + sensor_can.error());
  if (!plc.open(o.can_interface)) throw RealtimeError("CAN " + o.can_interface + ": " + plc.error());
  {
    const hal::CanFilter sf[] = {sensing::ati::base_filter(ecfg.base_id)};
    const hal::CanFilter pf[] = {{params::kTpdo1Base + node, 0x7FF},
                                 {params::kTpdo2Base + node, 0x7FF},
                                 {params::kEmcyBase + node, 0x7FF},
                                 {0x580u + node, 0x7FF}};
    if (sensor_can.set_filters(sf) != hal::IoResult::Ok || plc.set_filters(pf) != hal::IoResult::Ok)
      throw RealtimeError("CAN " + o.can_interface + ": setting the acceptance filters failed");
  }

  // --- the world, shared by the robot thread (this one) and the sensor thread ---
  std::mutex mu;
  const hal::MonotonicClock clock;
  const std::uint64_t t0 = clock.now_ns();
  auto now_s = [&] { return static_cast<double>(clock.now_ns() - t0) * 1e-9; };
  double t_world = 0;
  const double sub_s = sc.cycle_ms / 1000.0 / 16;  // the lockstep mode's sub-step
  auto advance_to = [&](double t) {                  // caller holds mu
    while (t_world < t) {
      const double h = std::min(sub_s, t - t_world);
      world.advance(h);
      t_world += h;
    }
  };
  emulators::AtiSensorEmulator sensor(ecfg, [&](double) {
    advance_to(now_s());
    return world.sensor_now();
  });
  std::atomic<bool> stop_sensor{false}, sensor_silent{false};
  std::thread sensor_thread([&] {
    set_fifo(o.emulator_priority);  // separate hardware: never above the interrupt threads (robot_emulator.hpp)
    pollfd pf{sensor_can.fd(), POLLIN, 0};
    while (!stop_sensor.load()) {
      if (tunnel) std::this_thread::sleep_for(std::chrono::microseconds(50));  // answers at their bus time
      else poll(&pf, 1, 10);  // blocks until a request: no timed wake-ups (bus timing is off), 10 ms to see stop
      if (sensor_silent.load()) {  // the fault test: a sensor that stopped answering (requests read, dropped)
        hal::CanFrame f;
        while (sensor_can.receive(f) == hal::IoResult::Ok) {
        }
        continue;
      }
      std::lock_guard<std::mutex> g(mu);
      sensor.pump(sensor_can, clock.now_ns() - t0);
    }
  });
  struct JoinSensor {
    std::atomic<bool>& stop;
    std::thread& t;
    ~JoinSensor() {
      stop = true;
      if (t.joinable()) t.join();
    }
  } join_sensor{stop_sensor, sensor_thread};

  // --- beltforced, or the device that runs already (configured over SDO as a PLC would) ---
  std::optional<ChildProcess> daemon;
  hal::Endpoint target{kLoopback, 0};
  auto device_log = [&] { return daemon ? daemon->log() : std::string("(device not started here: see its own log)"); };
  if (o.no_spawn) {
    target = parse_endpoint(o.target_rsi);
    facts.log_path = "(device at " + o.can_interface + ", RSI " + o.target_rsi + ")";
    std::unique_ptr<params::host::CanLink> cfg_link;
    try {
      cfg_link = params::host::open_can_link(o.can_interface);
    } catch (const std::exception& e) {
      throw RealtimeError(std::string("CAN ") + o.can_interface + ": " + e.what());
    }
    params::host::SdoConfigureReport cr;
    // The device's node comes up within the tunnel's greeting time: a few tries.
    for (int attempt = 0;; ++attempt) {
      try {
        cr = params::host::configure_over_sdo(*cfg_link, node, ps, 500);
        break;
      } catch (const params::host::SdoError& e) {
        if (attempt == 4) throw RealtimeError(std::string("configuring the device over SDO: ") + e.what());
      }
    }
    facts.sdo_config_read = cr.read;
    facts.sdo_config_written = cr.written;
    for (const auto& c : cr.changed) std::fprintf(stderr, "sim cell: configured %s\n", c.c_str());
    if (!cr.refused.empty()) {
      std::string all;
      for (const auto& r : cr.refused) all += "\n  " + r;
      throw RealtimeError("the device refused parts of the cell configuration:" + all);
    }
  } else {
    target.port = free_udp_port();
    std::vector<std::string> argv{o.beltforced, "--can", o.can_interface, "--robot", "127.0.0.1", "--rsi-bind",
                                  "127.0.0.1:" + std::to_string(target.port), "--watchdog", "none", "--param-file", param_path};
    if (o.rt_priority > 0) argv.insert(argv.end(), {"--rt-priority", std::to_string(o.rt_priority)});
    else argv.push_back("--no-realtime");
    if (o.relaxed_limits) argv.insert(argv.end(), {"--sensor-timeout-ms", "50"});
    facts.log_path = o.work_dir + "/beltforced-" + key + ".log";
    daemon.emplace(argv, facts.log_path);
    if (!daemon->wait_for_log("serving RSI", o.startup_timeout_ms))
      throw RealtimeError("beltforced did not start (log " + facts.log_path + "):\n" + daemon->log());
    if (daemon->log().find("parameters from") == std::string::npos)
      throw RealtimeError("beltforced did not load " + param_path + ":\n" + daemon->log());
  }
  hal::CanFrame nmt;
  nmt.id = 0;
  nmt.dlc = 2;
  nmt.data[0] = 0x01;  // NMT start: operational, the TPDOs flow
  nmt.data[1] = node;
  if (plc.send(nmt) != hal::IoResult::Ok) throw RealtimeError("CAN: NMT start not sent");
  // The driver's start-up sequence (calibration, matrix, counts), then samples at 1 kHz.
  for (int waited = 0;; waited += 10) {
    {
      std::lock_guard<std::mutex> g(mu);
      if (sensor.stats().sg_answers >= 100) break;
    }
    if (waited > o.startup_timeout_ms || (daemon && !daemon->running()))
      throw RealtimeError("the device's sensor driver did not reach the sampling state (ATI emulator: " +
                          std::to_string(sensor.stats().requests) + " requests, " + std::to_string(sensor.stats().sg_answers) +
                          " SG answers, " + std::to_string(sensor.stats().ignored) + " ignored; log " + facts.log_path + "):\n" +
                          device_log());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }

  // --- the robot program in real time ---
  PassProgram program(sc, profile, res);
  Telemetry tel;
  unsigned pending_cmd = 0, pending_tries = 0;  // the PLC's command awaiting its SDO answer
  std::deque<unsigned> queued_cmds;              // the program's commands behind it
  std::uint8_t pending_value = 0;
  std::uint64_t pending_sent_k = 0;
  bool tpdo2_seen = false;
  FaultWatch fw;
  auto drain_plc = [&] {
    hal::CanFrame f;
    while (plc.receive(f) == hal::IoResult::Ok) {
      if (f.id == params::kTpdo1Base + node && f.dlc == 8) {
        ++facts.tpdo1;
        tel.force_n = le32(f.data, 0) / 65536.0;
        tel.correction_mm = le32(f.data, 4) / 65536.0;
      } else if (f.id == params::kTpdo2Base + node && f.dlc == 8) {
        ++facts.tpdo2;
        tel.state = static_cast<app::CellState>(f.data[0]);
        tel.latched = le16(f.data, 2);
        tpdo2_seen = true;
      } else if (f.id == params::kEmcyBase + node && f.dlc == 8) {
        const unsigned fault = le16(f.data, 3);
        if (fault != 0) {
          ++facts.emcy_faults;
          if (o.no_spawn) std::fprintf(stderr, "sim cell: EMCY fault %u at t=%.3f s\n", fault, now_s());
          if (tel.new_fault == Fault::None) tel.new_fault = static_cast<Fault>(fault);
        }
      } else if (f.id == 0x580u + node) {
        const unsigned idx = le16(f.data, 1);
        if (idx == pending_cmd) pending_cmd = 0;  // answered (confirmed or aborted): no resend
        if (fw.phase > 0 && (idx == 0x2204 || idx == 0x2000)) {
          fw.reply = f;
          fw.has_reply = true;
        }
        if (f.data[0] == 0x60) ++facts.sdo_ok;
        else if (f.data[0] == 0x80) {
          ++facts.sdo_aborts;
          std::fprintf(stderr, "sim cell: SDO abort 0x%08X for 0x%04X at t=%.3f s\n", static_cast<unsigned>(le32(f.data, 4)), idx, now_s());
        }
      }
    }
  };
  // As a cell PLC does before it starts the robot program: a fault latched while the cell stood
  // idle (a sensor timeout while the emulated machine stalled during start-up) is reset, and the
  // program starts only from a clean IDLE. The fault is counted and reported; one that does not
  // clear, or comes back, fails the run as before.
  {
    auto settle = [&](int ms) {
      for (int waited = 0; waited < ms; waited += 5) {
        drain_plc();
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    };
    settle(10 * sc.cycle_ms + 50);  // a few TPDO2 periods
    if (!tpdo2_seen) throw RealtimeError("no TPDO2 telemetry from the device (log " + facts.log_path + "):\n" + device_log());
    for (int attempt = 0; tel.latched != 0 || tel.state == app::CellState::Fault; ++attempt) {
      if (attempt == 3)
        throw RealtimeError("fault " + std::to_string(tel.latched) + " latched before the pass and not cleared by 3 resets (log " +
                            facts.log_path + "):\n" + device_log());
      facts.prepass_faults.push_back(tel.latched);
      (void)plc.send(sdo_write_u8(node, command_index(app::CommandKind::Reset), 1));
      settle(10 * sc.cycle_ms + 50);
    }
    facts.sdo_ok = facts.sdo_aborts = 0;  // count the program's commands only
  }
  emu::RobotEmulator& robot = world.robot();
  // The scripted fault's progress (called with mu held, after drain_plc): the first FAULT after the
  // injection, and the refused write's SDO exchange one answer at a time.
  auto request = [&](const hal::CanFrame& req) {  // a refused-write request, resent by watch_fault
    fw.request = req;
    fw.sent_at_s = now_s();
    fw.tries = 1;
    (void)plc.send(req);
  };
  auto watch_fault = [&](bool robot_present) {
    if (!fw.fault_seen && tel.state == app::CellState::Fault && o.fault_kind != "refused-write") {
      fw.fault_seen = true;
      fw.code = tel.latched;
      fw.z_at_fault = robot_present ? robot.actual()[2] : 0.0;
      fw.correction_at_fault = tel.correction_mm;
    }
    if (fw.phase >= 3 && fw.phase < 5 && (tel.state == app::CellState::Fault || tel.latched != 0)) fw.faulted_after_write = true;
    if (!fw.has_reply) {
      if (fw.phase >= 1 && fw.phase <= 4 && fw.tries > 0 && fw.tries < 4 && now_s() > fw.sent_at_s + 0.3) {
        std::fprintf(stderr, "sim cell: no SDO answer for 0x%04X (refused-write step %d): resent at t=%.3f s\n",
                     le16(fw.request.data, 1), fw.phase, now_s());
        (void)plc.send(fw.request);
        fw.sent_at_s = now_s();
        ++fw.tries;
      }
      return;
    }
    fw.has_reply = false;
    const hal::CanFrame& f = fw.reply;
    const unsigned idx = le16(f.data, 1);
    const bool upload = (f.data[0] & 0xE0) == 0x40;
    if (fw.phase == 1 && idx == 0x2204 && upload) {
      fw.before = le32(f.data, 4);
      request(sdo_write_u32(node, 0x2000, params::kUnlockSignature));  // a PLC unlocks first, as for any write
      fw.phase = 2;
    } else if (fw.phase == 2 && idx == 0x2000) {
      request(sdo_write_u32(node, 0x2204, static_cast<std::uint32_t>(fx::q16::from_int(3).raw())));
      fw.phase = 3;
    } else if (fw.phase == 3 && idx == 0x2204) {
      fw.abort = f.data[0] == 0x80 ? static_cast<std::uint32_t>(le32(f.data, 4)) : 0u;
      fw.state_at_write = tel.state;
      request(sdo_upload(node, 0x2204));
      fw.phase = 4;
    } else if (fw.phase == 4 && idx == 0x2204 && upload) {
      fw.after = le32(f.data, 4);
      fw.state_at_done = tel.state;
      fw.phase = 5;
    }
  };
  double f_true = 0, correction_before = 0;
  std::uint64_t late_before = 0, stop_at = 0;
  bool in_program = false, stop_sent = false;
  double force_at_s = -1;
  bool fault_injected = false, fault_premature = false;
  app::CellState last_state = tel.state;
  const auto grace_cycles = static_cast<std::uint64_t>(1000 / sc.cycle_ms);  // 1 s for the final <Stop>
  emu::UdpRunOptions uo;
  uo.sensor = target;
  uo.record_latency = true;
  uo.fifo_priority = o.emulator_priority;
  uo.cycles = static_cast<std::uint64_t>((8.0 + profile.length_mm() / sc.feed_speed_mm_s + sc.dwell_s) * 1000 / sc.cycle_ms) +
              2 * grace_cycles;
  uo.guard = &mu;
  uo.before_cycle = [&](std::uint64_t k) {
    drain_plc();
    in_program = !program.done();
    if (in_program) {
      const app::Command cmd = program.command();
      // commands_from = robot: in the robot's packets as the shipped KRL example sets them (the
      // approach enables the cell and carries the pass's reference), not from the PLC.
      if (robot_commands) {
        if (cmd.kind == app::CommandKind::Approach) robot.robot_command(1, sc.f_ref_n);
        if (cmd.kind == app::CommandKind::Retract) robot.robot_command(2);
      } else if (cmd.kind != app::CommandKind::None && command_index(cmd.kind) != 0) {
        queued_cmds.push_back(command_index(cmd.kind));
      }
      // One SDO transfer at a time, as CiA 301 has a client do: the next command goes out once the
      // last one was answered (or given up), so a lost enable is resent before the approach follows.
      if (pending_cmd == 0 && !queued_cmds.empty()) {
        pending_cmd = queued_cmds.front();
        queued_cmds.pop_front();
        pending_value = 1;
        pending_sent_k = k;
        pending_tries = 1;
        (void)plc.send(sdo_write_u8(node, static_cast<std::uint16_t>(pending_cmd), pending_value));  // answered asynchronously (drain_plc)
      }
      // A PLC resends a command whose SDO answer did not come (a frame lost on the tunnel): after
      // 25 cycles, at most 3 times; the device's commands are idempotent in the states they apply to.
      if (pending_cmd != 0 && k > pending_sent_k + 25) {
        if (pending_tries < 4) {
          std::fprintf(stderr, "sim cell: no SDO answer for 0x%04X: resent at t=%.3f s\n", pending_cmd, now_s());
          (void)plc.send(sdo_write_u8(node, static_cast<std::uint16_t>(pending_cmd), pending_value));
          pending_sent_k = k;
          ++pending_tries;
        } else {
          pending_cmd = 0;
        }
      }
      f_true = world.begin_cycle(program.s_mm(), program.b_deg());
      late_before = robot.counters().late;
      correction_before = tel.correction_mm;
    } else if (!stop_sent) {  // program over: safe stop, the next reply carries <Stop>1</Stop>
      if (daemon) daemon->signal(SIGTERM);  // a device not started here just keeps running
      stop_sent = true;
      stop_at = k;
    } else if (k > stop_at + grace_cycles) {
      robot.finish();
    }
  };
  uo.after_cycle = [&](std::uint64_t) {
    advance_to(now_s());
    drain_plc();
    if (!in_program) return;
    // Progress a script can follow (the emulated-MCU tests write parameters mid-pass on it), and
    // the fault test's silent sensor, counted from the first FORCE the PLC saw.
    if (tel.state == app::CellState::Force && force_at_s < 0) {
      force_at_s = now_s();
      std::fprintf(stderr, "sim cell: FORCE at t=%.3f s\n", force_at_s);
    }
    if (o.fault_after_s >= 0 && force_at_s >= 0 && !fault_injected && !fault_premature && now_s() > force_at_s + o.fault_after_s &&
        (tel.state == app::CellState::Fault || tel.latched != 0)) {
      // The cell faulted before the injection (an emulator stall): this pass tells nothing of the step.
      fault_premature = true;
      std::fprintf(stderr, "sim cell: fault %u latched before the %s injection: no fault sequence row\n", tel.latched, o.fault_kind.c_str());
    }
    if (o.fault_after_s >= 0 && force_at_s >= 0 && !fault_injected && !fault_premature && now_s() > force_at_s + o.fault_after_s) {
      fault_injected = true;
      if (o.fault_kind == "saturate") sensor.faults().saturate_gage = 2;  // mu is held here
      else if (o.fault_kind == "rsi-loss") robot.finish();
      else if (o.fault_kind == "can-bus-off") {
        if constexpr (tunnel) (void)plc.report_bus_state(hal::CanBusState::BusOff);  // the bridge's controller state
        else inject_bus_off(o.can_interface);
      } else if (o.fault_kind == "refused-write") {
        request(sdo_upload(node, 0x2204));
        fw.phase = 1;
      } else sensor_silent = true;
      std::fprintf(stderr, "sim cell: %s from t=%.3f s\n", o.fault_kind == "sensor-silent" ? "sensor silent" : o.fault_kind.c_str(), now_s());
    }
    if (fault_injected) watch_fault(true);
    if (tel.state != last_state) {
      // The robot's side of it: how far the tool stands above (+) or presses into (-) the belt's surface.
      std::fprintf(stderr, "sim cell: state %u at t=%.3f s (latched %u, TPDO1 force %.2f N, correction %.3f mm, robot %.3f mm above the belt)\n",
                   static_cast<unsigned>(tel.state), now_s(), tel.latched, tel.force_n, tel.correction_mm,
                   robot.actual()[2] - CellWorld::kSurfaceZ);
      last_state = tel.state;
    }
    CycleObservation c;
    c.state = tel.state;
    c.fault = tel.new_fault;
    tel.new_fault = Fault::None;
    c.f_meas = tel.force_n;
    c.f_ref_now = kNaN;  // the ramped reference is not in the telemetry
    c.f_true = f_true;
    c.correction_mm = tel.correction_mm - correction_before;
    c.u_limit_mm = kNaN;
    c.kp = c.ki = c.kd = c.dkp = c.dki = c.dkd = c.lambda_p = c.lambda_d = kNaN;
    c.late = robot.counters().late != late_before;
    program.record(c, world.process());
  };
  const emu::RobotSummary sum = [&] {
    StallWatch stalls(facts);  // for the robot program only
    return emu::run_udp(robot, uo);
  }();
  if (fault_injected && o.fault_kind == "rsi-loss") {  // the robot is gone: the PLC watches the cell react
    // The PLC is separate hardware too: at the emulators' priority for the watch (at SCHED_OTHER
    // a saturated emulated CPU left it 5 % of the time, and 3 s of watching took 47 s), bounded by
    // the clock, not by its own iterations.
    set_fifo(o.emulator_priority);
    struct BackToOther {
      ~BackToOther() {
        sched_param sp{};
        (void)pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
      }
    } back_to_other;
    // 3 s, or until 1 s after the FAULT when that comes later, at most 10 s: the board's gap limit
    // counts its own clock, which a loaded host's emulator runs slow (a CI run saw the FAULT only
    // after 3 s of host time, and the step was reported as "none").
    const auto watch_start = std::chrono::steady_clock::now();
    auto watch_end = watch_start + std::chrono::seconds(10);
    bool end_set = false;
    while (std::chrono::steady_clock::now() < watch_end) {
      {
        std::lock_guard<std::mutex> g(mu);
        drain_plc();
        watch_fault(false);
      }
      if (fw.fault_seen && !end_set) {
        end_set = true;
        watch_end = std::max(watch_start + std::chrono::seconds(3), std::chrono::steady_clock::now() + std::chrono::seconds(1));
      }
      if (tel.state != last_state) {
        std::fprintf(stderr, "sim cell: state %u at t=%.3f s (latched %u, TPDO1 force %.2f N, correction %.3f mm, robot gone)\n",
                     static_cast<unsigned>(tel.state), now_s(), tel.latched, tel.force_n, tel.correction_mm);
        last_state = tel.state;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  std::fprintf(stderr, "sim cell: robot stopped (%s) at t=%.3f s, %.3f mm above the belt (TPDO2 state %u, latched %u)\n",
               emu::to_string(sum.stop), now_s(), robot.actual()[2] - CellWorld::kSurfaceZ, static_cast<unsigned>(tel.state), tel.latched);
  if constexpr (tunnel) {  // the bus recovers after the test (the bridge keeps its state for the next run)
    if (fault_injected && o.fault_kind == "can-bus-off") (void)plc.report_bus_state(hal::CanBusState::ErrorActive);
  }
  if (fault_injected) {
    char b[160];
    facts.fault_step = std::string(step_name(o.fault_kind));
    if (o.fault_kind == "refused-write") {
      if (fw.phase < 4) std::snprintf(b, sizeof b, "no SDO answer (step %d of the write)", fw.phase);
      else if (fw.abort == 0) std::snprintf(b, sizeof b, "accepted (no abort)");
      else std::snprintf(b, sizeof b, "none: SDO abort 0x%08X", static_cast<unsigned>(fw.abort));
      facts.fault_seen = b;
      const bool going_on = fw.phase == 5 && fw.state_at_write == app::CellState::Force && fw.state_at_done == app::CellState::Force &&
                            !fw.faulted_after_write;
      if (going_on && fw.before == fw.after) facts.fault_reaction = "none: FORCE goes on, the value is unchanged";
      else {
        std::snprintf(b, sizeof b, "state %u at the write, %u after, fault %s, 0x2204 %.3f -> %.3f N", static_cast<unsigned>(fw.state_at_write),
                      static_cast<unsigned>(fw.state_at_done), fw.faulted_after_write ? "yes" : "no", fw.before / 65536.0, fw.after / 65536.0);
        facts.fault_reaction = b;
      }
    } else if (!fw.fault_seen) {
      facts.fault_seen = "none";
      facts.fault_reaction = "none (no FAULT)";
    } else {
      const FaultInfo* fi = fault_info(static_cast<Fault>(fw.code));
      facts.fault_seen = std::to_string(fw.code) + " " + (fi ? std::string(fi->name) : "?");
      // Retract: the robot backs off the belt (+Z) after FAULT. Without the robot (RSI loss) nothing
      // can move: hold is the correction standing still while the PLC watches.
      if (o.fault_kind == "rsi-loss") facts.fault_reaction = std::fabs(tel.correction_mm - fw.correction_at_fault) < 0.01 ? "hold" : "moved without the robot";
      else facts.fault_reaction = robot.actual()[2] > fw.z_at_fault + 0.01 ? "retract" : "hold";
    }
    std::fprintf(stderr, "sim cell: fault sequence | %s | %s | %s |\n", facts.fault_step.c_str(), facts.fault_seen.c_str(),
                 facts.fault_reaction.c_str());
  }
  if (daemon) {
    if (!stop_sent) daemon->signal(SIGTERM);  // the robot stopped by itself (Timeout, POSCORR)
    facts.beltforced_exit = daemon->wait(3000);
    if (facts.beltforced_exit < 0) {
      daemon->signal(SIGKILL);
      daemon->wait(1000);
    }
  } else {
    facts.beltforced_exit = 0;  // not ours to stop
  }
  {
    std::lock_guard<std::mutex> g(mu);
    facts.sensor_requests = sensor.stats().requests;
    facts.sensor_answers = sensor.stats().sg_answers;
  }

  RunMetrics& m = res.metrics;
  m.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  m.cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  program.finish(world.process());
  facts.reached_force = program.reached_force();

  const auto& c = sum.counters;
  facts.robot_cycles = c.cycles;
  facts.robot_replies_ok = c.replies_ok;
  facts.robot_late = c.late;
  facts.robot_stale = c.stale_ipoc;
  facts.robot_malformed = c.malformed;
  facts.robot_wrong_type = c.wrong_type;
  facts.robot_slips = c.sender_slips;
  facts.robot_stop = emu::to_string(sum.stop);
  facts.rtt_p50_us = static_cast<double>(emu::percentile(sum.latency_ns, 0.5)) / 1e3;
  facts.rtt_p99_us = static_cast<double>(emu::percentile(sum.latency_ns, 0.99)) / 1e3;
  facts.rtt_p999_us = static_cast<double>(emu::percentile(sum.latency_ns, 0.999)) / 1e3;
  facts.rtt_max_us = static_cast<double>(emu::percentile(sum.latency_ns, 1.0)) / 1e3;

  facts.telemetry_latched = tel.latched;
  facts.telemetry_state = static_cast<unsigned>(tel.state);
  if (!daemon) {
    facts.latched_fault = tel.latched;
    facts.latched_name = "(TPDO2)";
    return res;
  }
  const std::string log = daemon->log();
  const auto stopped = log.rfind("beltforced: stopped");
  const std::string fin = stopped == std::string::npos ? std::string() : log.substr(stopped);
  facts.loop_cycles = last_uint(fin, "loop: cycles");
  facts.loop_late = last_uint(fin, "late_replies");
  {
    const auto at = fin.rfind("(budget ");
    facts.loop_budget_us = at == std::string::npos ? 0u : static_cast<unsigned>(std::strtoul(fin.c_str() + at + 8, nullptr, 10));
  }
  facts.loop_gaps = last_uint(fin, "gaps");
  facts.loop_missed = last_uint(fin, "missed_cycles");
  {  // "reply latency us: last=.. mean=.. max=..": the max after mean (not the packet interval's)
    const auto at = fin.rfind("mean=");
    facts.loop_max_us = at == std::string::npos ? 0u : last_uint(fin.substr(at, fin.find(';', at) - at), "max");
  }
  facts.loop_p50 = last_word(fin, "p50<=");
  facts.loop_p99 = last_word(fin, "p99<=");
  facts.rsi_missing_ipoc = last_uint(fin, "missing_ipoc");
  facts.rsi_malformed = last_uint(fin, "malformed");
  facts.robot_delay_total = last_uint(fin, "delay_total");
  {
    const auto at = fin.rfind("cell: latched fault ");
    if (at != std::string::npos) {
      std::istringstream ls(fin.substr(at + 20));
      ls >> facts.latched_fault >> facts.latched_name;
    }
  }
  if (fin.empty()) facts.latched_name = "? (beltforced printed no final report)";
  return res;
}

}  // namespace

RunResult run_cell_realtime(const Scenario& sc, const BladeProfile& profile, const ControllerChoice& choice,
                            const RealtimeOptions& o, RealtimeFacts& facts) {
  if (sc.passes != 1) throw RealtimeError("passes = " + std::to_string(sc.passes) + ": repeated passes run in lockstep only");
  if (is_udp_spec(o.can_interface)) return run_with<cantunnel_host::UdpCanPort>(sc, profile, choice, o, facts);
  if (if_nametoindex(o.can_interface.c_str()) == 0) throw RealtimeError("no CAN interface '" + o.can_interface + "'");
  return run_with<hal::SocketCanPort>(sc, profile, choice, o, facts);
}

std::string realtime_section(const std::vector<RunResult>& runs, const std::vector<RealtimeFacts>& facts) {
  std::ostringstream md;
  char line[1024];
  md << "\n## Real time: beltforced (separate process) over SocketCAN and UDP\n\n"
        "The robot emulator sent RSI over UDP on 127.0.0.1 in real time; the ATI emulator answered beltforced's "
        "driver on the CAN interface; commands went as SDO writes, force and state came back as TPDOs (the force "
        "columns above are beltforced's compensated force as its TPDO1 reports it, one TPDO period behind; the "
        "gain columns of the traces are empty: the gains are not in the telemetry). The robot runs the shipped RSI "
        "settings: HOLDON=0 (a late cycle holds).\n";
  if (!facts.empty() && facts[0].relaxed_limits)
    md << "\n**Relaxed time limits** (emulated machine): sample age 200 ms, sensor timeout 500 ms, RSI missing 100 "
          "cycles, step budget 100 ms, robot Delay rise 1000, 50 ms per sensor request; the robot emulator's RSI Timeout "
          "raised from 100 late cycles to 10^6. Latency figures from a TCG VM are emulated, not a real-time claim.\n";
  md << "\n| run | reached FORCE | robot cycles | replies ok | late (robot's Delay) | stale IPOC | RTT p50 / p99 / p99.9 / max us | "
        "emulator slips | beltforced cycles | late replies (budget) | gaps / missed cycles | step p50 / p99 / max us | "
        "latched fault | beltforced exit | TPDO1 / TPDO2 / EMCY | SDO ok / aborts |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < runs.size() && i < facts.size(); ++i) {
    const RealtimeFacts& f = facts[i];
    std::snprintf(line, sizeof line,
                  "| %s | %s | %llu | %llu | %llu | %llu | %.0f / %.0f / %.0f / %.0f | %llu | %u | %u (%u us) | %u / %u | <=%s / <=%s / %u | "
                  "%u %s | %d | %u / %u / %u | %u / %u |\n",
                  runs[i].controller.label.c_str(), f.reached_force ? "yes" : "NO", static_cast<unsigned long long>(f.robot_cycles),
                  static_cast<unsigned long long>(f.robot_replies_ok), static_cast<unsigned long long>(f.robot_late),
                  static_cast<unsigned long long>(f.robot_stale), f.rtt_p50_us, f.rtt_p99_us, f.rtt_p999_us, f.rtt_max_us,
                  static_cast<unsigned long long>(f.robot_slips), f.loop_cycles, f.loop_late, f.loop_budget_us, f.loop_gaps,
                  f.loop_missed, f.loop_p50.c_str(), f.loop_p99.c_str(), f.loop_max_us, f.latched_fault, f.latched_name.c_str(),
                  f.beltforced_exit, f.tpdo1, f.tpdo2, f.emcy_faults, f.sdo_ok, f.sdo_aborts);
    md << line;
  }
  for (std::size_t i = 0; i < runs.size() && i < facts.size(); ++i)
    for (unsigned f : facts[i].prepass_faults)
      md << "\n" << runs[i].controller.label << ": fault " << f << " latched while the cell stood idle before the pass; the PLC reset it.";
  md << "\nbeltforced logs: ";
  for (const auto& f : facts) md << "`" << f.log_path << "` ";
  md << "\n";
  return md.str();
}

std::string realtime_keyvalues(const std::vector<RunResult>& runs, const std::vector<RealtimeFacts>& facts) {
  std::ostringstream s;
  for (std::size_t i = 0; i < runs.size() && i < facts.size(); ++i) {
    const RealtimeFacts& f = facts[i];
    const RunMetrics& m = runs[i].metrics;
    const std::string k = run_key(runs[i].controller) + ".";
    s << k << "reached_force=" << (f.reached_force ? 1 : 0) << "\n"
      << k << "completed=" << (m.completed ? 1 : 0) << "\n"
      << k << "band_min_n=" << m.band_min << "\n"
      << k << "band_max_n=" << m.band_max << "\n"
      << k << "rms_error_n=" << m.rms_error << "\n"
      << k << "removal_error_pct=" << m.removal_mean_error_pct << "\n"
      << k << "faults=" << m.fault_count << "\n"
      << k << "first_fault=" << m.first_fault << "\n"
      << k << "latched_fault=" << f.latched_fault << "\n"
      << k << "beltforced_exit=" << f.beltforced_exit << "\n"
      << k << "robot_stop=" << f.robot_stop << "\n"
      << k << "robot_cycles=" << f.robot_cycles << "\n"
      << k << "robot_late=" << f.robot_late << "\n"
      << k << "robot_slips=" << f.robot_slips << "\n"
      << k << "rtt_p99_us=" << f.rtt_p99_us << "\n"
      << k << "beltforced_cycles=" << f.loop_cycles << "\n"
      << k << "beltforced_late_replies=" << f.loop_late << "\n"
      << k << "beltforced_missed_cycles=" << f.loop_missed << "\n"
      << k << "rsi_missing_ipoc=" << f.rsi_missing_ipoc << "\n"
      << k << "tpdo1=" << f.tpdo1 << "\n"
      << k << "sdo_aborts=" << f.sdo_aborts << "\n"
      << k << "sdo_ok=" << f.sdo_ok << "\n"
      << k << "prepass_resets=" << f.prepass_faults.size() << "\n"
      << k << "max_stall_ms=" << f.max_stall_ms << "\n"
      << k << "stalls_over_20ms=" << f.stalls_over_20ms << "\n"
      << k << "sdo_config_read=" << f.sdo_config_read << "\n"
      << k << "sdo_config_written=" << f.sdo_config_written << "\n"
      << k << "final_state=" << f.telemetry_state << "\n"
      << k << "final_latched=" << f.telemetry_latched << "\n";
    if (!f.fault_step.empty())
      s << k << "fault_step=" << f.fault_step << "\n" << k << "fault_seen=" << f.fault_seen << "\n" << k << "fault_reaction=" << f.fault_reaction << "\n";
  }
  return s.str();
}

}  // namespace bf::cellsim
