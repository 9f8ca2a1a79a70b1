// beltforced's RSI session logic (boards/linux-rt/rsi_session.hpp): when the link is restarted so
// a reconnecting old-RSI robot's greeting is not fault 203, and the robot's Delay counter per
// session. The same path end to end over UDP: tests/vcan/beltforced_vcan_test.cpp.
#include "boards/linux-rt/rsi_session.hpp"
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
