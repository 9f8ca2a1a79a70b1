// RSI sessions end to end on the virtual HAL, with the robot emulator: the link's session
// detector (firmware/rsi/rsi_session.hpp, unit-tested in rsi_session_test.cpp beside it) as the
// daemon and the MCU cell use it. A reconnecting old-RSI robot's greeting is no fault 203 after a
// silence and after an immediate restart from a new source port; the one case left (an immediate
// restart from the same port) is shown as what it is. Over real UDP: tests/vcan/beltforced_vcan_test.cpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>

#include "tests/host/runtime_rig.hpp"
#include "firmware/rsi/rsi_link.hpp"
#include "firmware/sensing/frames.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "hal/virtual/virtual_clock.hpp"
#include "hal/virtual/virtual_datagram.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"

#include <CppUTest/TestHarness.h>

namespace {

constexpr std::uint64_t kMs = 1'000'000;
constexpr bf::hal::Endpoint kCell{0x0A000001, 49152};
constexpr std::uint32_t kRobotIp = 0x0A000002;

// The robot's socket on `port` (bound once: RSI_ON again on the same port reuses it).
struct RobotSockets {
  std::array<bf::hal::VirtualDatagramPort*, 5> at{};
  std::array<std::uint16_t, 5> port{};
  bf::hal::VirtualDatagramPort* get(bf::hal::VirtualDatagramNet& net, std::uint16_t p) {
    for (std::size_t i = 0; i < at.size(); ++i) {
      if (at[i] == nullptr) {
        at[i] = net.bind(bf::hal::Endpoint{kRobotIp, p});
        port[i] = p;
      }
      if (port[i] == p) return at[i];
    }
    return nullptr;
  }
};

void send(bf::hal::VirtualDatagramPort* from, const std::string& p) {
  (void)from->send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(p.data()), p.size()), kCell);
}

// One old-RSI session of `cycles` packets (the greeting first) from `port`, served by `link`.
struct LinkRig {
  bf::hal::VirtualDatagramNet net;
  bf::hal::VirtualDatagramPort* cell = net.bind(kCell);
  bf::FaultLog faults;
  RobotSockets robots;
  std::uint64_t t = 0;
  bf::rsi::RsiLink<bf::hal::VirtualDatagramPort> link;
  explicit LinkRig(std::uint16_t robot_port) : link(*cell, config(robot_port), &faults) {}
  static bf::rsi::LinkConfig config(std::uint16_t robot_port) {
    bf::rsi::LinkConfig lc;
    lc.robot = bf::hal::Endpoint{kRobotIp, robot_port};
    return lc;
  }
  void session(std::uint16_t port, int cycles, std::uint64_t ipoc_start) {
    bf::hal::VirtualDatagramPort* robot = robots.get(net, port);
    CHECK(robot != nullptr);
    bf::emu::RobotEmulatorConfig rc;
    rc.old_rsi_greeting = true;
    rc.ipoc_start = ipoc_start;
    bf::emu::RobotEmulator emu(rc);
    for (int k = 0; k < cycles; ++k) {
      send(robot, emu.next_packet());
      for (;;) {
        const auto r = link.poll(t);
        if (r.event == bf::rsi::LinkEvent::Idle) break;
        if (r.event == bf::rsi::LinkEvent::Packet) (void)link.reply(bf::rsi::SenReply{});
      }
      std::array<std::uint8_t, 2048> buf{};
      bf::hal::Endpoint from{};
      for (std::int32_t n; (n = robot->receive(std::span<std::uint8_t>(buf), from)) > 0;)
        emu.on_reply(std::string_view(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n)));
      if (k > 0) emu.end_cycle();  // the greeting (k = 0) opens no cycle: IPOC advances per cycle
      t += 4 * kMs;
    }
  }
};

}  // namespace

TEST_GROUP(RsiSessionEndToEnd){};

// RSI_OFF ... RSI_ON after 1.5 s, same source port: Silence.
TEST(RsiSessionEndToEnd, GreetingAfterASilenceIsTaken) {
  LinkRig rig(0);
  rig.session(49152, 20, 4208862);
  rig.t += 1500 * kMs;
  rig.session(49152, 20, 4208862 + 80 + 1500);  // the controller's ms clock ran on
  UNSIGNED_LONGS_EQUAL(2, rig.link.counters().greetings);
  UNSIGNED_LONGS_EQUAL(0, rig.faults.count(bf::Fault::RsiMissingIpoc));
  UNSIGNED_LONGS_EQUAL(2 * 19, rig.link.counters().replies);
  UNSIGNED_LONGS_EQUAL(2, rig.link.session().n.sessions);
  UNSIGNED_LONGS_EQUAL(1, rig.link.session().n.silence);
}

// RSI_OFF; RSI_ON at once (the next cycle), a new socket: SourcePort. This was fault 203 while a
// session was told by silence alone.
TEST(RsiSessionEndToEnd, ImmediateRestartFromANewPortIsANewSession) {
  LinkRig rig(0);
  rig.session(49152, 20, 4208862);
  rig.session(49153, 20, 4208862 + 80);
  UNSIGNED_LONGS_EQUAL(2, rig.link.counters().greetings);
  UNSIGNED_LONGS_EQUAL(0, rig.faults.count(bf::Fault::RsiMissingIpoc));
  UNSIGNED_LONGS_EQUAL(2 * 19, rig.link.counters().replies);
  UNSIGNED_LONGS_EQUAL(1, rig.link.session().n.source_port);
}

// What is left: an immediate restart from the same port (a robot configured to a fixed source
// port). The greeting carries nothing to tell it by, so it is fault 203 (counted, not fatal), and
// the session is told by the next packet only if its IPOC went back (here: the emulator restarts
// its IPOC) -- with a millisecond clock IPOC it would not be told at all until the next silence.
TEST(RsiSessionEndToEnd, ImmediateRestartFromTheSamePortIsToldByIpocOnly) {
  LinkRig rig(49152);
  rig.session(49152, 20, 4208862);
  rig.session(49152, 20, 4208862);
  UNSIGNED_LONGS_EQUAL(1, rig.link.counters().greetings);
  UNSIGNED_LONGS_EQUAL(1, rig.faults.count(bf::Fault::RsiMissingIpoc));
  UNSIGNED_LONGS_EQUAL(1, rig.link.session().n.ipoc_back);
  UNSIGNED_LONGS_EQUAL(2 * 19, rig.link.counters().replies);
}

namespace {

using TheCell = bf::testrig::Runtime;

// runtime::CellRuntime (every board's composition) with no sensor: it stays IDLE (and asks the robot to stop),
// the link answers every packet. `silence_cycles` between sessions, each from `port + session`.
struct CellRig {
  bf::hal::VirtualClock clock;
  bf::hal::VirtualCanBus bus;
  bf::hal::VirtualDatagramNet net;
  bf::hal::VirtualCanPort* can = bus.attach();
  bf::hal::VirtualDatagramPort* udp = net.bind(kCell);
  RobotSockets robots;
  bf::hal::VirtualParamStore store;
  bf::hal::VirtualWatchdog wd{clock};
  TheCell cell;
  CellRig() : cell(*can, *udp, clock, stored(store), wd) {
    bus.attach();
    (void)cell.boot();
  }
  // The record the cell boots from: the defaults with the robot's address (any source port).
  static bf::hal::VirtualParamStore& stored(bf::hal::VirtualParamStore& s) {
    bf::params::ParamSet p = bf::params::default_param_set();
    p.cell.rsi.robot = bf::hal::Endpoint{kRobotIp, 0};
    std::array<std::uint8_t, bf::params::kMaxRecord> rec{};
    const std::size_t n = bf::params::encode_record(p, 1, std::span<std::uint8_t>(rec));
    (void)s.save(std::span<const std::uint8_t>(rec.data(), n));
    return s;
  }
  void run(int sessions, int silence_cycles, bool new_port) {
    for (int session = 0; session < sessions; ++session) {
      const std::uint16_t port = static_cast<std::uint16_t>(49152 + (new_port ? session : 0));
      bf::hal::VirtualDatagramPort* robot_udp = robots.get(net, port);
      CHECK(robot_udp != nullptr);
      bf::emu::RobotEmulatorConfig rc;
      rc.old_rsi_greeting = true;
      bf::emu::RobotEmulator robot(rc);
      for (int k = 0; k < 30; ++k) {
        send(robot_udp, robot.next_packet());
        for (int i = 0; i < 16; ++i) {
          clock.advance_ns(250'000);
          cell.poll();
        }
        std::array<std::uint8_t, 2048> buf{};
        bf::hal::Endpoint from{};
        for (std::int32_t n; (n = robot_udp->receive(std::span<std::uint8_t>(buf), from)) > 0;)
          robot.on_reply(std::string_view(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n)));
        if (k > 0) robot.end_cycle();  // the greeting (k = 0) opens no cycle
      }
      for (int i = 0; i < silence_cycles * 16; ++i) {
        clock.advance_ns(250'000);
        cell.poll();
      }
    }
  }
};

}  // namespace

// A robot that reconnects after more than the 100-cycle session gap greets again: answered,
// its greeting no fault.
TEST(RsiSessionEndToEnd, CellTakesTheGreetingAfterASilence) {
  CellRig rig;
  rig.run(2, 102, false);
  UNSIGNED_LONGS_EQUAL(2, rig.cell.link().counters().greetings);
  UNSIGNED_LONGS_EQUAL(0, rig.cell.faults().count(bf::Fault::RsiMissingIpoc));
  UNSIGNED_LONGS_EQUAL(2 * 29, rig.cell.link().counters().accepted);
  UNSIGNED_LONGS_EQUAL(2 * 29, rig.cell.link().counters().replies);  // (without a sensor they carry <Stop>)
  UNSIGNED_LONGS_EQUAL(2, rig.cell.counters().sessions);
}

// ... and one that restarts at once from a new source port (3 sessions, no silence).
TEST(RsiSessionEndToEnd, CellTakesTheGreetingOfAnImmediateRestartFromANewPort) {
  CellRig rig;
  rig.run(3, 0, true);
  UNSIGNED_LONGS_EQUAL(3, rig.cell.link().counters().greetings);
  UNSIGNED_LONGS_EQUAL(0, rig.cell.faults().count(bf::Fault::RsiMissingIpoc));
  UNSIGNED_LONGS_EQUAL(3 * 29, rig.cell.link().counters().replies);
  UNSIGNED_LONGS_EQUAL(3, rig.cell.counters().sessions);
  UNSIGNED_LONGS_EQUAL(2, rig.cell.link().session().n.source_port);
}

namespace {

// The cell pressing on a spring belt (as tests/host/cell_integration_test.cpp, compact): the
// emulated ATI sensor sees the contact force of whichever robot is running now.
struct ForceRig {
  bf::hal::VirtualClock clock;
  bf::hal::VirtualCanBus bus;
  bf::hal::VirtualDatagramNet net;
  bf::hal::VirtualCanPort* cell_can = bus.attach();
  bf::hal::VirtualCanPort* sensor_can = bus.attach();
  bf::hal::VirtualDatagramPort* cell_udp = net.bind(kCell);
  bf::hal::VirtualDatagramPort* robot_udp = nullptr;
  bf::hal::VirtualParamStore store;
  bf::hal::VirtualWatchdog wd{clock};
  std::unique_ptr<bf::emu::RobotEmulator> robot;
  std::unique_ptr<bf::emulators::AtiSensorEmulator> sensor;
  std::unique_ptr<TheCell> cell;
  std::uint16_t port = 49152;

  ForceRig() {
    robot_udp = net.bind(bf::hal::Endpoint{kRobotIp, port});
    robot = std::make_unique<bf::emu::RobotEmulator>(bf::emu::RobotEmulatorConfig{});
    bf::params::ParamSet p = bf::params::default_param_set();
    p.cell.rsi.robot = bf::hal::Endpoint{kRobotIp, 0};
    p.cell.contact_stiffness_n_per_mm = bf::fx::q16::from_double(15.0);
    std::array<std::uint8_t, bf::params::kMaxRecord> rec{};
    const std::size_t n = bf::params::encode_record(p, 1, std::span<std::uint8_t>(rec));
    (void)store.save(std::span<const std::uint8_t>(rec.data(), n));
    sensor = std::make_unique<bf::emulators::AtiSensorEmulator>(bf::emulators::AtiEmulatorConfig{}, [this](double) {
      const auto& p = robot->actual();
      const double f = 15.0 * std::max(0.0, 799.0 - p[2]);  // belt surface 1 mm below the start
      const bf::Rot3 r = bf::sensing::rot_from_kuka_abc(bf::fx::q16::from_double(p[3]), bf::fx::q16::from_double(p[4]),
                                                        bf::fx::q16::from_double(p[5]));
      bf::emulators::WrenchSi w{};
      for (std::size_t i = 0; i < 3; ++i) w[i] = r.m[2][i].to_double() * f;
      return w;
    });
    cell = std::make_unique<TheCell>(*cell_can, *cell_udp, clock, store, wd);
    (void)cell->boot();
  }
  void cycle() {
    if (robot->running()) send(robot_udp, robot->next_packet());
    for (int i = 0; i < 40; ++i) {
      clock.advance_ns(100'000);
      sensor->pump(*sensor_can, clock.now_ns());
      cell->poll();
    }
    std::array<std::uint8_t, 2048> buf{};
    bf::hal::Endpoint from{};
    for (std::int32_t n; (n = robot_udp->receive(std::span<std::uint8_t>(buf), from)) > 0;)
      robot->on_reply(std::string_view(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n)));
    if (robot->running()) robot->end_cycle();
  }
  void run_cycles(int n) {
    for (int i = 0; i < n; ++i) cycle();
  }
  // RSI_OFF; RSI_ON at once: a new RSI context (POSCORR total 0) at the pose reached, a new socket.
  void restart_rsi() {
    bf::emu::RobotEmulatorConfig rc;
    rc.start_pose = robot->actual();
    rc.ipoc_start = robot->ipoc() + 4;  // the controller's ms clock runs on
    robot = std::make_unique<bf::emu::RobotEmulator>(rc);
    robot_udp = net.bind(bf::hal::Endpoint{kRobotIp, ++port});
  }
  bf::app::CellState state() const { return cell->loop_state().sm.state; }
};

}  // namespace

// Why the firmware's POSCORR total restarts with the session: RSI_ON restarts the robot's total
// at 0, and the cell's limiter must count the same thing or its +-5 mm envelope is off by what
// the last session used. A robot pressing in FORCE restarts RSI at once from a new port: it has
// restarted (part of) its program under the cell, so the cell does not press on with the old
// integral: RsiSessionRestarted (208, Hold): FAULT, no further correction, <Stop> to the robot.
// The cell's total follows the new robot's total (0: nothing sent since), not old + new.
TEST(RsiSessionEndToEnd, RestartFromANewPortWhilePressingHoldsStopsAndRestartsThePoscorrTotal) {
  ForceRig r;
  r.run_cycles(75);
  CHECK(r.cell->command({bf::app::CommandKind::Tare, {}}));
  r.run_cycles(100);
  CHECK(r.cell->command({bf::app::CommandKind::Enable, bf::fx::q16::one()}));
  CHECK(r.cell->command({bf::app::CommandKind::Approach, {}}));
  for (int n = 0; n < 1000 && r.state() != bf::app::CellState::Force; ++n) r.cycle();
  CHECK(r.state() == bf::app::CellState::Force);
  r.run_cycles(200);
  const double before = r.robot->total_correction()[2];
  CHECK(before < -0.5);  // pressed into the belt
  DOUBLES_EQUAL(before, r.cell->loop_state().limiter.total.z.to_double(), 1e-3);
  CHECK(r.cell->faults().latched() == bf::Fault::None);

  r.restart_rsi();
  r.run_cycles(200);
  const double after = r.robot->total_correction()[2];
  std::printf("\n[rsi_session] POSCORR Z total: session 1 %.4f mm; session 2 robot %.4f mm, cell limiter %.4f mm\n",
              before, after, r.cell->loop_state().limiter.total.z.to_double());
  CHECK(r.state() == bf::app::CellState::Fault);
  CHECK(r.cell->faults().latched() == bf::Fault::RsiSessionRestarted);
  UNSIGNED_LONGS_EQUAL(1, r.cell->faults().count(bf::Fault::RsiSessionRestarted));
  CHECK(!r.robot->running());  // the first reply of the new session carried <Stop>
  CHECK(r.robot->stop_reason() == bf::emu::StopReason::StopRequested);
  UNSIGNED_LONGS_EQUAL(2, r.cell->counters().sessions);
  UNSIGNED_LONGS_EQUAL(1, r.cell->link().session().n.source_port);
  DOUBLES_EQUAL(0.0, after, 1e-9);  // nothing sent in the new session
  DOUBLES_EQUAL(after, r.cell->loop_state().limiter.total.z.to_double(), 1e-3);
}

// The robot restarts RSI while the cell is IDLE (it starts its program): no fault.
TEST(RsiSessionEndToEnd, RestartFromANewPortInIdleIsNotAFault) {
  ForceRig r;
  r.run_cycles(50);
  r.restart_rsi();
  r.run_cycles(50);
  CHECK(r.state() == bf::app::CellState::Idle);
  CHECK(r.robot->running());
  UNSIGNED_LONGS_EQUAL(2, r.cell->counters().sessions);
  UNSIGNED_LONGS_EQUAL(0, r.cell->faults().count(bf::Fault::RsiSessionRestarted));
  CHECK(r.cell->faults().latched() == bf::Fault::None);
}

// The session detector's limits are parameters (0x2504-0x2506): written over SDO in IDLE they reach
// the link at once, counted in the cell's cycle; the rest of the rsi section (here <AK>) restarts
// the link with it (not correcting). A gap below the packets-missing limit is refused.
TEST(RsiSessionEndToEnd, SdoWritesHandTheSessionLimitsToTheLink) {
  bf::testrig::Rig r;
  const bool ak = r.cell->config().rsi.send_ak;
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x2504, 0, 300, 4));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x2505, 0, 400, 4));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x2506, 0, 0, 1));
  UNSIGNED_LONGS_EQUAL(0, r.sdo_write(0x2502, 0, ak ? 0 : 1, 1));
  const bf::rsi::SessionConfig& s = r.cell->link().config().session;
  UNSIGNED_LONGS_EQUAL(300, s.gap_cycles);
  UNSIGNED_LONGS_EQUAL(400, s.jump_cycles);
  CHECK_FALSE(s.use_ipoc);
  UNSIGNED_LONGS_EQUAL(r.cell->config().cycle_us, s.cycle_us);
  CHECK(r.cell->link().config().send_ak != ak);
  CHECK(r.sdo_write(0x2504, 0, r.cell->config().rsi_missing_limit_cycles - 1u, 4) != 0);
  UNSIGNED_LONGS_EQUAL(300, r.cell->link().config().session.gap_cycles);
}
