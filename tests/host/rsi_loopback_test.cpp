// Robot emulator <-> firmware RsiLink over real UDP on loopback (hal/linux UdpLink on both ends),
// in real time at 4 ms. Timing is reported, never asserted (the machine is shared); what is
// asserted is protocol behaviour: IPOC echoed, no malformed/stale/wrong-type reply, wrong peer
// ignored.
#include <cstdio>

#include "host-tools/lib/emulators/robot_emulator.hpp"
#include "host-tools/lib/emulators/rsi_responder.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::emu;

TEST_GROUP(RsiLoopback){};

TEST(RsiLoopback, RealTimeFourMillisecondCyclesOverUdp) {
  ResponderConfig rc;
  rc.link.robot = hal::Endpoint{0x7F000001, 0};  // robot on 127.0.0.1, any port
  rc.request.z = fx::q16::from_double(0.002);
  UdpRsiResponder fw(rc, hal::Endpoint{0x7F000001, 0});
  RobotEmulator emu(RobotEmulatorConfig{});
  UdpRunOptions o;
  o.sensor = fw.local();
  o.cycles = 500;  // 2 s
  o.record_latency = true;
  const RobotSummary s = run_udp(emu, o);
  fw.stop();
  std::printf("\n  loopback 4 ms: %llu cycles, %llu ok, %llu late, p50 %.1f us, p99 %.1f us, max %.1f us\n",
              static_cast<unsigned long long>(s.counters.cycles), static_cast<unsigned long long>(s.counters.replies_ok),
              static_cast<unsigned long long>(s.counters.late), static_cast<double>(percentile(s.latency_ns, 0.5)) / 1e3,
              static_cast<double>(percentile(s.latency_ns, 0.99)) / 1e3, static_cast<double>(percentile(s.latency_ns, 1.0)) / 1e3);
  CHECK(s.stop == StopReason::Completed);
  CHECK_EQUAL(0U, s.counters.malformed);
  CHECK_EQUAL(0U, s.counters.wrong_type);
  CHECK_EQUAL(0U, s.counters.duplicates);
  CHECK(s.counters.replies_ok > 400);
  // The robot integrated what the firmware sent: 0.0020 mm per answered cycle (+ HOLDON repeats).
  DOUBLES_EQUAL(0.002 * static_cast<double>(s.counters.replies_ok + s.counters.holdon_repeats), s.total_correction[2], 1e-6);
  const ResponderStats st = fw.stats();
  CHECK_EQUAL(st.link.accepted, st.link.replies);
  CHECK_EQUAL(0U, st.link.malformed);
}

TEST(RsiLoopback, AnotherAddressIsNotAnswered) {
  ResponderConfig rc;
  rc.link.robot = hal::Endpoint{0x7F000001, 0};  // only 127.0.0.1 is the robot
  UdpRsiResponder fw(rc, hal::Endpoint{0x7F000001, 0});
  RobotEmulatorConfig cfg;
  cfg.timeout = 20;
  RobotEmulator emu(cfg);
  UdpRunOptions o;
  o.bind = hal::Endpoint{0x7F000002, 0};  // the "robot" sends from 127.0.0.2
  o.sensor = fw.local();
  o.cycles = 200;
  const RobotSummary s = run_udp(emu, o);
  fw.stop();
  CHECK(s.stop == StopReason::Timeout);
  CHECK_EQUAL(0U, s.counters.replies_ok);
  CHECK_EQUAL(20U, fw.stats().link.wrong_peer);
  CHECK_EQUAL(0U, fw.stats().link.replies);
}
