// beltforced end to end on a real vcan: the daemon (a child process) runs the ATI driver against
// the sensor emulator (this process, its own SocketCAN socket) and answers the KUKA robot
// emulator over UDP on 127.0.0.1 in real time; SIGUSR1 prints its loop statistics; SIGTERM
// answers the next packet with a zero correction and <Stop>1</Stop>, then the daemon exits 0.
// Functional assertions only (every packet answered exactly once, well-formed, safe stop); the
// timing figures are printed, never asserted: inside the emulated VM a cycle can stall for tens
// of milliseconds, and the daemon then reacts with its numbered faults, as it should.
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "firmware/params/param_record.hpp"
#include "hal/linux/file_param_store.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/socketcan_port.hpp"
#include "hal/linux/udp_link.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"
#include "tests/vcan/vcan_env.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using bf::vcan_test::Child;

namespace {
constexpr std::uint32_t kLoopback = 0x7F000001;

// The sensor emulator on its own thread, pumping its socket until stopped.
struct SensorThread {
  hal::SocketCanPort port;
  std::atomic<bool> stop{false};
  std::thread t;
  explicit SensorThread(const std::string& ifname) {
    CHECK_TEXT(port.open(ifname), port.error().c_str());
    t = std::thread([this] {
      // the sensor is separate hardware: above the daemon where permitted (root in the VM), below
      // the interrupt threads (emu::kEmulatorFifoPriority says why)
      sched_param sp{};
      sp.sched_priority = emu::kEmulatorFifoPriority;
      pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
      emulators::AtiEmulatorConfig cfg;
      cfg.model_bus_timing = false;
      cfg.turnaround_ns = 0;  // answer as soon as the request is read: no timed wake-ups needed
      // no contact: the cell approaches at a constant 0.02 mm per cycle and never presses, so the
      // run stays inside POSCORR (a constant contact force without a plant would wind the
      // controller up to the limits; closed-loop behaviour is tested in the host cell suites)
      emulators::AtiSensorEmulator emu(cfg, [](double) { return emulators::WrenchSi{0, 0, 0, 0, 0, 0}; });
      const hal::MonotonicClock clock;
      pollfd pf{port.fd(), POLLIN, 0};
      while (!stop) {
        poll(&pf, 1, 5);  // block on the socket: a busy loop would starve the emulated VM's one CPU
        emu.pump(port, clock.now_ns());
      }
    });
  }
  ~SensorThread() {
    stop = true;
    t.join();
  }
};

// A parameter record with the time limits widened for the emulated VM, where one cycle can stall
// for tens of milliseconds: the test is about the daemon's path, not its timing.
void write_vm_params(const std::string& path) {
  params::ParamSet p = params::default_param_set();
  p.cell.force_max_age_us = 200'000;
  p.cell.sensor_timeout_us = 500'000;
  p.cell.rsi_missing_limit_cycles = 100;
  p.cell.step_budget_us = 100'000;
  p.cell.rsi_late_limit = 1000;
  static std::array<std::uint8_t, params::kMaxRecord> rec{};
  const std::size_t n = params::encode_record(p, 1, rec);
  CHECK(n > 0);
  hal::FileParamStore store(path);
  CHECK(store.save(std::span<const std::uint8_t>(rec.data(), n)) == hal::IoResult::Ok);
}

std::uint16_t free_udp_port() {
  hal::UdpLink probe;
  probe.open(hal::Endpoint{kLoopback, 0});
  return probe.local().port;
}

// A free port other than `a` and `b` (a robot's new source port after a restart).
std::uint16_t free_udp_port_except(std::uint16_t a, std::uint16_t b) {
  std::uint16_t p = free_udp_port();
  while (p == a || p == b) p = free_udp_port();
  return p;
}

// beltforced for the robot at 127.0.0.1, serving RSI on 127.0.0.1:port, with the test's parameter
// record, no watchdog and a 50 ms sensor timeout; `extra` appended.
std::vector<std::string> daemon_args(const std::string& ifname, std::uint16_t port, const std::string& params,
                                     std::vector<std::string> extra) {
  std::vector<std::string> a{std::string(BF_BIN_DIR) + "/beltforced", "--can", ifname, "--robot", "127.0.0.1",
                             "--rsi-bind", "127.0.0.1:" + std::to_string(port), "--watchdog", "none",
                             "--param-file", params, "--sensor-timeout-ms", "50"};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}
}  // namespace

TEST_GROUP(BeltforcedOverVcan) {
  std::string ifname;
  void setup() override { ifname = bf::vcan_test::interface_or_fail(); }
};

TEST(BeltforcedOverVcan, AnswersEveryCycleAndStopsSafely) {
  // like the daemon: no demand paging (over 9p in the VM) during the timed run, where permitted
  mlockall(MCL_CURRENT | MCL_FUTURE);
  SensorThread sensor(ifname);
  const std::uint16_t port = free_udp_port();
  const std::string params = "/tmp/bf_vcan_params_" + std::to_string(getpid()) + ".bin";
  write_vm_params(params);
  // real-time set-up where permitted (root in the VM), below the emulators
  Child d(daemon_args(ifname, port, params,
                      {"--approach-on-start", "yes", "--rt-priority", std::to_string(emu::kDeviceUnderTestFifoPriority)}));
  std::string line, log;
  CHECK_TEXT(d.wait_for("parameters from", 5000, line, log), log.c_str());  // our record was taken
  CHECK_TEXT(d.wait_for("serving RSI", 5000, line, log), log.c_str());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // sensor start-up

  emu::RobotEmulatorConfig rc;
  rc.timeout = 1000;  // count late cycles, do not stop on them: the figure is reported below
  emu::RobotEmulator robot(rc);
  emu::UdpRunOptions uo;
  uo.sensor = hal::Endpoint{kLoopback, port};
  uo.cycles = 150;  // 0.6 s of approach (0.02 mm per cycle: 3 mm, inside POSCORR)
  uo.record_latency = true;
  uo.fifo_priority = emu::kEmulatorFifoPriority;  // SCHED_FIFO where permitted, below the kernel's interrupt threads
  const emu::RobotSummary sum = emu::run_udp(robot, uo);
  const auto& c = sum.counters;
  std::printf("\n  beltforced over vcan: robot stop %s, %llu cycles, %llu replies ok, %llu late, RTT p50 %.0f us p99 %.0f us\n",
              emu::to_string(sum.stop), static_cast<unsigned long long>(c.cycles), static_cast<unsigned long long>(c.replies_ok),
              static_cast<unsigned long long>(c.late), emu::percentile(sum.latency_ns, 0.5) / 1e3,
              emu::percentile(sum.latency_ns, 0.99) / 1e3);
  UNSIGNED_LONGS_EQUAL(0, c.malformed);
  UNSIGNED_LONGS_EQUAL(0, c.wrong_type);
  CHECK(c.replies_ok > 0);
  CHECK_TEXT(sum.stop == emu::StopReason::Completed || sum.stop == emu::StopReason::StopRequested, log.c_str());

  // the last packet may still be in the daemon's socket (a late reply): let it drain first
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  CHECK(d.signal(SIGUSR1));
  CHECK_TEXT(d.wait_for("loop: cycles=", 3000, line, log), log.c_str());
  CHECK_TEXT(d.wait_for("rsi: datagrams=", 3000, line, log), log.c_str());
  unsigned datagrams = 0, accepted = 0, replies = 0;
  CHECK_TEXT(std::sscanf(line.c_str(), "rsi: datagrams=%u accepted=%u replies=%u", &datagrams, &accepted, &replies) == 3, line.c_str());
  // every robot packet reached the daemon and was answered exactly once, however late
  UNSIGNED_LONGS_EQUAL(c.cycles, datagrams);
  UNSIGNED_LONGS_EQUAL(c.cycles, accepted);
  UNSIGNED_LONGS_EQUAL(c.cycles, replies);
  CHECK_TEXT(d.wait_for("ati: state=", 3000, line, log), log.c_str());
  CHECK_TEXT(d.wait_for("cell: latched", 3000, line, log), log.c_str());
  if (sum.stop == emu::StopReason::Completed)  // no fault stopped the motion: it approached
    CHECK(robot.total_correction()[0] != 0.0 || robot.total_correction()[2] != 0.0);
  std::printf("  daemon: %s\n", line.c_str());

  // safe stop: the robot keeps sending every cycle; after SIGTERM the daemon answers one more
  // packet with a zero correction and <Stop>1</Stop> and exits. The last reply must be that one.
  hal::UdpLink r;
  CHECK(r.open(hal::Endpoint{kLoopback, 0}));
  std::atomic<bool> sending{true};
  std::thread robot_side([&] {
    // the robot is separate hardware, as in run_udp above: at the emulators' priority, or on a
    // loaded emulator the sensor thread (FIFO 40) and beltforced (FIFO 30) left this sender no
    // CPU for the daemon's 250 ms safe-stop grace ("no reply around SIGTERM", seen once)
    sched_param sp{};
    sp.sched_priority = emu::kEmulatorFifoPriority;
    (void)pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    emu::RobotEmulator again(rc);
    while (sending) {
      const std::string pkt = again.next_packet();
      (void)r.send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(pkt.data()), pkt.size()),
                hal::Endpoint{kLoopback, port});
      again.end_cycle();
      std::this_thread::sleep_for(std::chrono::milliseconds(4));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(40));
  CHECK(d.signal(SIGTERM));
  const int rc_exit = d.wait();
  sending = false;
  robot_side.join();
  std::array<std::uint8_t, 1024> buf{};
  hal::Endpoint from{};
  std::string last;
  int replies_seen = 0;
  for (std::int32_t n; (n = r.receive(buf, from)) != 0;)
    if (n > 0) {
      last.assign(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n));
      ++replies_seen;
    }
  CHECK_TEXT(replies_seen > 0, "no reply around SIGTERM");
  const auto sen = emu::read_sen(last);
  CHECK_TEXT(sen.has_value(), last.c_str());
  if (sen) {
    CHECK_TEXT(sen->stop, last.c_str());
    CHECK(sen->rkorr.has_value());
    if (sen->rkorr)
      for (double v : *sen->rkorr) DOUBLES_EQUAL(0.0, v, 0.0);
  }
  LONGS_EQUAL(0, rc_exit);
  std::remove(params.c_str());
}

TEST(BeltforcedOverVcan, ForeignSenderIsNeverAnswered) {
  SensorThread sensor(ifname);
  const std::uint16_t port = free_udp_port();
  // the robot is 127.0.0.2: our 127.0.0.1 socket is a foreign peer
  Child d({std::string(BF_BIN_DIR) + "/beltforced", "--can", ifname, "--robot", "127.0.0.2", "--rsi-bind",
           "127.0.0.1:" + std::to_string(port), "--no-realtime", "--watchdog", "none", "--param-file", "/tmp/bf_none.bin"});
  std::string line, log;
  CHECK_TEXT(d.wait_for("serving RSI", 5000, line, log), log.c_str());
  emu::RobotEmulator robot(emu::RobotEmulatorConfig{});
  hal::UdpLink r;
  CHECK(r.open(hal::Endpoint{kLoopback, 0}));
  const std::string pkt = robot.next_packet();
  for (int i = 0; i < 5; ++i)
    (void)r.send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(pkt.data()), pkt.size()), hal::Endpoint{kLoopback, port});
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::array<std::uint8_t, 1024> buf{};
  hal::Endpoint from{};
  LONGS_EQUAL(0, r.receive(buf, from));
  CHECK(d.signal(SIGUSR1));
  CHECK_TEXT(d.wait_for("wrong_peer=5", 3000, line, log), log.c_str());
  CHECK(d.signal(SIGTERM));
  LONGS_EQUAL(0, d.wait());  // silent robot: exits after the 250 ms grace without a reply
}

TEST(BeltforcedOverVcan, CanopenNodeSharesTheBusWithTheSensor) {
  SensorThread sensor(ifname);
  hal::SocketCanPort master;  // a CANopen master / PLC on the same bus
  CHECK(master.open(ifname));
  const hal::CanFilter node_frames[] = {{0x700, 0x780}, {0x580, 0x780}};  // heartbeat/boot-up, SDO responses
  CHECK(master.set_filters(node_frames) == bf::hal::IoResult::Ok);
  const std::uint16_t port = free_udp_port();
  Child d({std::string(BF_BIN_DIR) + "/beltforced", "--can", ifname, "--robot", "127.0.0.1", "--rsi-bind",
           "127.0.0.1:" + std::to_string(port), "--no-realtime", "--watchdog", "none", "--param-file", "/tmp/bf_none.bin"});
  std::string line, log;
  CHECK_TEXT(d.wait_for("CANopen node 0x10", 5000, line, log), log.c_str());
  auto wait_frame = [&](std::uint32_t id, hal::CanFrame& out) {
    for (int i = 0; i < 3000; ++i) {
      while (master.receive(out) == hal::IoResult::Ok)
        if (out.id == id) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  };
  hal::CanFrame f;
  CHECK_TEXT(wait_frame(0x710, f), "no boot-up/heartbeat from node 0x10");  // boot-up 0x00 or heartbeat
  // SDO expedited upload of 0x1017:00 (producer heartbeat time, u16, default 1000 ms)
  hal::CanFrame req;
  req.id = 0x610;
  req.dlc = 8;
  req.data = {0x40, 0x17, 0x10, 0x00, 0, 0, 0, 0};
  CHECK(master.send(req) == hal::IoResult::Ok);
  CHECK_TEXT(wait_frame(0x590, f), "no SDO response");
  UNSIGNED_LONGS_EQUAL(8, f.dlc);
  UNSIGNED_LONGS_EQUAL(0x4B, f.data[0]);  // expedited, 2 bytes
  UNSIGNED_LONGS_EQUAL(0x17, f.data[1]);
  UNSIGNED_LONGS_EQUAL(0x10, f.data[2]);
  UNSIGNED_LONGS_EQUAL(1000, f.data[4] | (f.data[5] << 8));
  CHECK(d.signal(SIGUSR1));
  CHECK_TEXT(d.wait_for("ati: state=", 3000, line, log), log.c_str());
  // the sensor kept running alongside (state 2 = Running) unless the VM starved it
  std::printf("\n  daemon with CANopen traffic: %s\n", line.c_str());
  CHECK(d.signal(SIGTERM));
  LONGS_EQUAL(0, d.wait());
}

// "Nothing allocates after start-up", held to on the daemon itself: beltforced_alloc_watch is
// beltforced with a process-wide malloc/new counter around Daemon::run() (tests/alloc). It serves
// a robot approaching on a sensor's forces, a PLC's SDO reads and writes, a status print and the
// safe stop; every allocation in that time, on any thread, is counted.
TEST(BeltforcedOverVcan, NothingAllocatesWhileServing) {
  SensorThread sensor(ifname);
  hal::SocketCanPort plc;
  CHECK(plc.open(ifname));
  const hal::CanFilter sdo_answers[] = {{0x590, 0x7FF}};
  CHECK(plc.set_filters(sdo_answers) == bf::hal::IoResult::Ok);
  const std::uint16_t port = free_udp_port();
  const std::string params = "/tmp/bf_vcan_params_alloc_" + std::to_string(getpid()) + ".bin";
  write_vm_params(params);
  std::vector<std::string> args = daemon_args(ifname, port, params, {"--no-realtime", "--approach-on-start", "yes"});
  args[0] = std::string(BF_BIN_DIR) + "/beltforced_alloc_watch";
  Child d(args);
  std::string line, log;
  CHECK_TEXT(d.wait_for("serving RSI", 5000, line, log), log.c_str());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // sensor start-up
  // the PLC: reads of 0x1017 and 0x2200 (F_ref), a write of F_ref (accepted or refused: both paths
  // are the node's), then the answers drained
  auto sdo = [&](std::array<std::uint8_t, 8> data) {
    hal::CanFrame req;
    req.id = 0x610;
    req.dlc = 8;
    req.data = data;
    CHECK(plc.send(req) == hal::IoResult::Ok);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  };
  sdo({0x40, 0x17, 0x10, 0x00, 0, 0, 0, 0});
  sdo({0x40, 0x00, 0x22, 0x00, 0, 0, 0, 0});
  sdo({0x23, 0x00, 0x22, 0x00, 0x00, 0x00, 0x10, 0x00});  // 16 N in Q15.16
  int answers = 0;
  hal::CanFrame f;
  for (int i = 0; i < 200 && answers < 3; ++i) {
    while (plc.receive(f) == hal::IoResult::Ok) ++answers;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  CHECK_TEXT(answers == 3, "the node did not answer the PLC's three SDO requests");

  emu::RobotEmulatorConfig rc;
  rc.timeout = 1000;
  emu::RobotEmulator robot(rc);
  emu::UdpRunOptions uo;
  uo.sensor = hal::Endpoint{kLoopback, port};
  uo.cycles = 150;
  const emu::RobotSummary sum = emu::run_udp(robot, uo);
  CHECK(sum.counters.replies_ok > 0);
  CHECK(d.signal(SIGUSR1));
  CHECK_TEXT(d.wait_for("cell: latched", 3000, line, log), log.c_str());
  CHECK(d.signal(SIGTERM));
  CHECK_TEXT(d.wait_for("alloc-watch: while serving:", 5000, line, log), log.c_str());
  LONGS_EQUAL(0, d.wait());
  CHECK_TEXT(log.find("hook not live") == std::string::npos, log.c_str());
  std::size_t m = 99, n = 99, fr = 99;
  CHECK_TEXT(std::sscanf(line.c_str(), "alloc-watch: while serving: malloc=%zu new=%zu free=%zu", &m, &n, &fr) == 3, line.c_str());
  std::printf("\n  beltforced serving %llu robot cycles, 3 SDO requests, a status print and the safe stop: %s\n",
              static_cast<unsigned long long>(sum.counters.cycles), line.c_str());
  UNSIGNED_LONGS_EQUAL(0, m);
  UNSIGNED_LONGS_EQUAL(0, n);
  UNSIGNED_LONGS_EQUAL(0, fr);
  std::remove(params.c_str());
}

// Two robot sessions against one daemon, each greeting with old RSI's empty <Rob> first; between
// them either silence longer than the session gap or an immediate restart from a new source port.
// The daemon's link must open a new session each time: both greetings taken (not fault 203
// rsi_missing_ipoc), every packet answered. Returns the daemon's "robot:" statistics line.
namespace {
std::string two_sessions(const std::string& ifname, bool new_port, const char* label) {
  SensorThread sensor(ifname);
  const std::uint16_t port = free_udp_port();
  const std::string params = "/tmp/bf_vcan_params_2s_" + std::to_string(getpid()) + ".bin";
  write_vm_params(params);
  Child d(daemon_args(ifname, port, params, {"--no-realtime"}));
  std::string line, log;
  CHECK_TEXT(d.wait_for("serving RSI", 5000, line, log), log.c_str());
  std::uint64_t sent = 0;
  std::uint16_t last_robot_port = 0;
  for (int session = 0; session < 2; ++session) {
    emu::RobotEmulatorConfig rc;
    rc.old_rsi_greeting = true;
    rc.timeout = 1000;
    emu::RobotEmulator robot(rc);
    emu::UdpRunOptions uo;
    uo.sensor = hal::Endpoint{kLoopback, port};
    if (new_port) {
      last_robot_port = free_udp_port_except(last_robot_port, port);
      uo.bind = hal::Endpoint{kLoopback, last_robot_port};
    }
    uo.cycles = 25;
    const emu::RobotSummary sum = emu::run_udp(robot, uo);
    sent += sum.counters.cycles;
    UNSIGNED_LONGS_EQUAL(0, sum.counters.malformed);
    if (!new_port && session == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1300));  // > the 400 ms gap
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  CHECK(d.signal(SIGUSR1));
  CHECK_TEXT(d.wait_for("rsi: datagrams=", 3000, line, log), log.c_str());
  unsigned datagrams = 0, accepted = 0, replies = 0, missing = 0, range = 0, greetings = 0;
  const auto at = line.find("missing_ipoc=");
  CHECK_TEXT(at != std::string::npos, line.c_str());
  CHECK(std::sscanf(line.c_str(), "rsi: datagrams=%u accepted=%u replies=%u", &datagrams, &accepted, &replies) == 3);
  CHECK_TEXT(std::sscanf(line.c_str() + at, "missing_ipoc=%u out_of_range=%u greetings=%u", &missing, &range, &greetings) == 3,
             line.c_str());
  std::printf("\n  %s: %s\n", label, line.c_str());
  UNSIGNED_LONGS_EQUAL(sent + 2, datagrams);  // every packet and both greetings reached the daemon
  UNSIGNED_LONGS_EQUAL(sent, accepted);
  UNSIGNED_LONGS_EQUAL(2, greetings);
  UNSIGNED_LONGS_EQUAL(0, missing);
  CHECK_TEXT(d.wait_for("robot: sessions=2", 3000, line, log), log.c_str());
  std::printf("  %s\n", line.c_str());
  CHECK(d.signal(SIGTERM));
  LONGS_EQUAL(0, d.wait());
  std::remove(params.c_str());
  return line;
}
}  // namespace

// Issue 5: the robot reconnects (RSI_OFF, RSI_ON) after more than the session gap (100 cycles,
// 400 ms at 4 ms: firmware/rsi/rsi_session.hpp) from the same port.
TEST(BeltforcedOverVcan, ReconnectWithOldRsiGreetingIsNotAFault) { two_sessions(ifname, false, "reconnect"); }

// The robot restarts its RSI context at once (RSI_OFF; RSI_ON in KRL): a new socket on a new
// source port, no silence: the new session is found by the port change.
TEST(BeltforcedOverVcan, ImmediateRestartFromANewSourcePortIsANewSession) {
  const std::string robot_line = two_sessions(ifname, true, "immediate restart");
  CHECK_TEXT(robot_line.find("new_by_port=1") != std::string::npos, robot_line.c_str());
}

// The robot restarts RSI at once (new source port) while the daemon approaches the belt
// (--approach-on-start): a new session while correcting is fault 208 rsi_session_restarted
// (Hold): the first reply of the new session carries <Stop>1</Stop>, and the daemon does not
// approach again by itself. (The reconnect cases above restart in IDLE: no fault.)
TEST(BeltforcedOverVcan, RestartWhileApproachingHoldsAndStopsTheRobot) {
  SensorThread sensor(ifname);
  const std::uint16_t port = free_udp_port();
  const std::string params = "/tmp/bf_vcan_params_rs_" + std::to_string(getpid()) + ".bin";
  write_vm_params(params);
  Child d(daemon_args(ifname, port, params, {"--no-realtime", "--approach-on-start", "yes"}));
  std::string line, log;
  CHECK_TEXT(d.wait_for("serving RSI", 5000, line, log), log.c_str());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // sensor start-up
  emu::RobotSummary sum[2];
  std::uint16_t robot_port = 0;
  for (int session = 0; session < 2; ++session) {
    emu::RobotEmulatorConfig rc;
    rc.timeout = 1000;
    emu::RobotEmulator robot(rc);
    emu::UdpRunOptions uo;
    uo.sensor = hal::Endpoint{kLoopback, port};
    robot_port = free_udp_port_except(robot_port, port);
    uo.bind = hal::Endpoint{kLoopback, robot_port};
    uo.cycles = 25;  // 0.1 s of approach (0.02 mm per cycle, no contact)
    sum[session] = emu::run_udp(robot, uo);
  }
  std::printf("\n  restart while approaching: session 1 robot stop %s after %llu cycles; session 2 robot stop %s after %llu cycles\n",
              emu::to_string(sum[0].stop), static_cast<unsigned long long>(sum[0].counters.cycles), emu::to_string(sum[1].stop),
              static_cast<unsigned long long>(sum[1].counters.cycles));
  // Session 1 must have approached without a fault, or the restart is not seen while correcting.
  CHECK_TEXT(sum[0].stop == emu::StopReason::Completed, log.c_str());
  CHECK_TEXT(sum[1].stop == emu::StopReason::StopRequested, log.c_str());
  // Stopped by the reply to its first packet: 1-2 cycles, plus one for every cycle that reply came
  // late (the robot sends on while it waits; seen once in the TCG PREEMPT_RT guest: 3 cycles).
  const auto& c1 = sum[1].counters;
  CHECK_TEXT(c1.cycles <= 2 + c1.late + c1.sender_slips, ("cycles " + std::to_string(c1.cycles) + ", late " +
                                                           std::to_string(c1.late)).c_str());
  CHECK_TEXT(d.wait_for("fault 208 rsi_session_restarted", 3000, line, log), log.c_str());
  std::printf("  %s\n", line.c_str());
  CHECK(d.signal(SIGTERM));
  LONGS_EQUAL(0, d.wait());
  std::remove(params.c_str());
}
