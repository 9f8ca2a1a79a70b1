// beltforced's RSI session logic (boards/linux-rt/rsi_session.hpp): when the link is restarted so
// a reconnecting old-RSI robot's greeting is not fault 203, and the robot's Delay counter per
// session. The same path end to end over UDP: tests/vcan/beltforced_vcan_test.cpp. The MCU's
// app::Cell has the same rule with its own gap (100 cycles): the last test.
#include "boards/linux-rt/rsi_session.hpp"
#include "firmware/app/cell.hpp"
#include "hal/virtual/virtual_can.hpp"
#include "hal/virtual/virtual_clock.hpp"
#include "firmware/rsi/rsi_link.hpp"
#include "hal/virtual/virtual_datagram.hpp"
#include "host-tools/lib/emulators/robot_emulator.hpp"

#include <CppUTest/TestHarness.h>

using bf::linuxrt::RsiSession;

namespace {
constexpr std::uint64_t kMs = 1'000'000;
}

TEST_GROUP(RsiSession){};

TEST(RsiSession, FirstPacketAndPacketsAfterTheGapOpenSessions) {
  RsiSession s(1000 * kMs);
  CHECK(s.restart_link_due(5 * kMs));
  CHECK(s.on_packet(5 * kMs));
  CHECK(s.first_session());
  for (std::uint64_t t = 9; t < 2000; t += 4) {
    CHECK_FALSE(s.restart_link_due(t * kMs));
    CHECK_FALSE(s.on_packet(t * kMs));
  }
  // 1 s of silence exactly is still the same session; a little more is a new one
  CHECK_FALSE(s.restart_link_due(1997 * kMs + 1000 * kMs));
  CHECK(s.restart_link_due(1997 * kMs + 1000 * kMs + 1));
  CHECK(s.on_packet(3100 * kMs));
  CHECK_FALSE(s.first_session());
  UNSIGNED_LONGS_EQUAL(2, s.sessions());
}

TEST(RsiSession, DelayCounterSummedOverSessions) {
  RsiSession s(1000 * kMs);
  s.on_packet(1 * kMs);
  s.on_delay(3);
  s.on_packet(5 * kMs);
  s.on_delay(7);  // cumulative within a session: the last value counts
  UNSIGNED_LONGS_EQUAL(7, s.delay_this_session());
  s.on_packet(2000 * kMs);  // RSI_ON again: the robot's counter restarts
  UNSIGNED_LONGS_EQUAL(0, s.delay_this_session());
  s.on_delay(2);
  UNSIGNED_LONGS_EQUAL(2, s.delay_this_session());
  UNSIGNED_LONGS_EQUAL(9, s.delay_total());
}

// The daemon's use: restart the link when restart_link_due() before polling. An old-RSI robot
// that reconnects after the gap greets again; without the restart that greeting is fault 203.
TEST(RsiSession, ReconnectGreetingIsNotAFaultWhenTheLinkIsRestarted) {
  for (bool with_restart : {false, true}) {
    bf::hal::VirtualDatagramNet net;
    const bf::hal::Endpoint robot_ep{0x0A000002, 49152}, cell_ep{0x0A000001, 49152};
    auto* cell = net.bind(cell_ep);
    auto* robot = net.bind(robot_ep);
    bf::FaultLog faults;
    bf::rsi::LinkConfig lc;
    lc.robot = robot_ep;
    bf::rsi::RsiLink<bf::hal::VirtualDatagramPort> link(*cell, lc, &faults);
    RsiSession session(1000 * kMs);
    std::uint64_t t = 0;
    for (int run = 0; run < 2; ++run) {
      bf::emu::RobotEmulatorConfig rc;
      rc.old_rsi_greeting = true;
      bf::emu::RobotEmulator emu(rc);
      for (int k = 0; k < 20; ++k) {
        const std::string p = emu.next_packet();
        robot->send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(p.data()), p.size()), cell_ep);
        if (with_restart && session.restart_link_due(t)) link.restart();
        for (;;) {
          const auto r = link.poll();
          if (r.event == bf::rsi::LinkEvent::Idle) break;
          if (r.event == bf::rsi::LinkEvent::Packet) {
            session.on_packet(t);
            link.reply(bf::rsi::SenReply{});
          }
        }
        t += 4 * kMs;
      }
      t += 1500 * kMs;  // RSI_OFF ... RSI_ON
    }
    if (with_restart) {
      UNSIGNED_LONGS_EQUAL(2, link.counters().greetings);
      UNSIGNED_LONGS_EQUAL(0, link.counters().missing_ipoc);
      UNSIGNED_LONGS_EQUAL(0, faults.count(bf::Fault::RsiMissingIpoc));
    } else {  // the case the restart exists for: the second greeting is counted as a bad packet
      UNSIGNED_LONGS_EQUAL(1, link.counters().greetings);
      UNSIGNED_LONGS_EQUAL(1, link.counters().missing_ipoc);
    }
    UNSIGNED_LONGS_EQUAL(2 * 19, link.counters().accepted);
  }
}

// app::Cell (the MCU board's wiring) on the virtual HAL: a robot that reconnects after more than
// the cell's 100-cycle session gap and greets again is answered, and its greeting is no fault.
TEST(RsiSession, CellTakesTheGreetingOfAReconnectingRobot) {
  using TheCell = bf::app::Cell<bf::hal::VirtualCanPort, bf::hal::VirtualDatagramPort, bf::hal::VirtualClock>;
  const bf::hal::Endpoint robot_ep{0x0A000002, 49152}, cell_ep{0x0A000001, 49152};
  bf::hal::VirtualClock clock;
  bf::hal::VirtualCanBus bus;
  bf::hal::VirtualDatagramNet net;
  auto* cell_can = bus.attach();
  bus.attach();  // no sensor: the cell stays IDLE (and asks the robot to stop), the link answers every packet
  auto* cell_udp = net.bind(cell_ep);
  auto* robot_udp = net.bind(robot_ep);
  bf::app::CellConfig cfg = bf::app::default_cell_config();
  cfg.rsi.robot = robot_ep;
  TheCell cell(*cell_can, *cell_udp, clock, cfg);
  cell.start();
  for (int session = 0; session < 2; ++session) {
    bf::emu::RobotEmulatorConfig rc;
    rc.old_rsi_greeting = true;
    bf::emu::RobotEmulator robot(rc);
    for (int k = 0; k < 30; ++k) {
      const std::string p = robot.next_packet();
      robot_udp->send_to(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(p.data()), p.size()), cell_ep);
      for (int i = 0; i < 16; ++i) {
        clock.advance_ns(250'000);
        cell.poll();
        cell.on_datagram();
      }
      std::array<std::uint8_t, 2048> buf{};
      bf::hal::Endpoint from{};
      for (std::int32_t n; (n = robot_udp->receive(std::span<std::uint8_t>(buf), from)) > 0;)
        robot.on_reply(std::string_view(reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n)));
      if (k > 0) robot.end_cycle();  // the greeting (k = 0) opens no cycle
    }
    for (int i = 0; i < 102 * 16; ++i) {  // silent for 102 cycles: RSI_OFF ... RSI_ON
      clock.advance_ns(250'000);
      cell.poll();
      cell.on_datagram();
    }
  }
  UNSIGNED_LONGS_EQUAL(2, cell.link().counters().greetings);
  UNSIGNED_LONGS_EQUAL(0, cell.link().counters().missing_ipoc);
  UNSIGNED_LONGS_EQUAL(0, cell.faults().count(bf::Fault::RsiMissingIpoc));
  UNSIGNED_LONGS_EQUAL(2 * 29, cell.link().counters().accepted);
  UNSIGNED_LONGS_EQUAL(2 * 29, cell.link().counters().replies);  // (without a sensor they carry <Stop>)
}
