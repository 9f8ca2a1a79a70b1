// The robot emulator against the firmware's RSI path, in lockstep (deterministic, in-process over
// hal/virtual): the robot's rules (IPOC echo, late count and Timeout, HOLDON, Stop, POSCORR) and
// the firmware's (limits, wrong peer, old RSI greeting) checked against each other.
#include <cmath>
#include <optional>
#include <string>

#include "host-tools/lib/emulators/robot_emulator.hpp"
#include "host-tools/lib/emulators/rsi_responder.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::emu;

namespace {

ResponderConfig request_z(double mm) {
  ResponderConfig rc;
  rc.request.z = fx::q16::from_double(mm);
  return rc;
}

}  // namespace

TEST_GROUP(RsiEmulator){};

TEST(RsiEmulator, PacketsAreRealRsi3Format) {
  RobotEmulator emu(RobotEmulatorConfig{});
  const std::string p = emu.next_packet();
  STRCMP_EQUAL(
      "<Rob Type=\"KUKA\"><RIst X=\"500.0000\" Y=\"0.0000\" Z=\"800.0000\" A=\"0.0000\" B=\"90.0000\" C=\"0.0000\"/>"
      "<RSol X=\"500.0000\" Y=\"0.0000\" Z=\"800.0000\" A=\"0.0000\" B=\"90.0000\" C=\"0.0000\"/>"
      "<AIPos A1=\"0.0000\" A2=\"-90.0000\" A3=\"90.0000\" A4=\"0.0000\" A5=\"90.0000\" A6=\"0.0000\"/>"
      "<ASPos A1=\"0.0000\" A2=\"-90.0000\" A3=\"90.0000\" A4=\"0.0000\" A5=\"90.0000\" A6=\"0.0000\"/>"
      "<Delay D=\"0\"/><IPOC>4208862</IPOC></Rob>",
      p.c_str());
  CHECK(p.size() < 1024);
  emu.end_cycle();
  CHECK(emu.next_packet().find("<Delay D=\"1\"/><IPOC>4208866</IPOC>") != std::string::npos);  // +4 ms
}

TEST(RsiEmulator, FirmwareAnswersEveryCycleInLockstep) {
  RobotEmulator emu(RobotEmulatorConfig{});
  VirtualRsiResponder fw(ResponderConfig{});
  const RobotSummary s = run_lockstep(emu, [&](std::string_view p) { return fw.answer(p); }, 5000);
  CHECK(s.passed());
  CHECK_EQUAL(5000U, s.counters.replies_ok);
  CHECK_EQUAL(0U, s.counters.late);
  CHECK(s.stop == StopReason::Completed);
  CHECK_EQUAL(5000U, fw.stats().link.accepted);
}

TEST(RsiEmulator, RelativeCorrectionIsIntegratedThroughTheLagAndStopsAtPoscorr) {
  RobotEmulatorConfig cfg;
  RobotEmulator emu(cfg);
  VirtualRsiResponder fw(request_z(0.01));  // 0.01 mm/cycle = 2.5 mm/s at 4 ms
  run_lockstep(emu, [&](std::string_view p) { return fw.answer(p); }, 100);
  // 100 increments of exactly "0.0100" on the wire.
  DOUBLES_EQUAL(1.0, emu.total_correction()[2], 1e-9);
  // RIst lags RSol: the exact discrete first-order lag of a ramp of v per cycle settles at
  // v * e^(-dt/T) / (1 - e^(-dt/T)) = 0.01 * 0.582 mm with T = dt.
  const double a = std::exp(-1.0);
  DOUBLES_EQUAL(0.01 * a / (1.0 - a), emu.commanded()[2] - emu.actual()[2], 1e-6);

  RobotEmulator emu2(cfg);
  VirtualRsiResponder fw2(request_z(0.01));
  const RobotSummary s = run_lockstep(emu2, [&](std::string_view p) { return fw2.answer(p); }, 2000);
  CHECK(s.passed());  // the firmware stops at exactly 5.0000 mm, so POSCORRMON never trips
  DOUBLES_EQUAL(5.0, s.total_correction[2], 1e-9);
  CHECK(fw2.stats().total_clipped > 1000);
}

TEST(RsiEmulator, WithoutTheFirmwareLimiterPoscorrStopsTheRobot) {
  RobotEmulator emu(RobotEmulatorConfig{});
  int k = 0;
  auto raw = [&](std::string_view p) -> std::optional<std::string> {
    const auto at = p.find("<IPOC>") + 6;
    const std::string ipoc(p.substr(at, p.find('<', at) - at));
    ++k;
    return "<Sen Type=\"ImFree\"><RKorr X=\"0.0000\" Y=\"0.0000\" Z=\"0.1000\" A=\"0.0000\" B=\"0.0000\" C=\"0.0000\"/><IPOC>" +
           ipoc + "</IPOC></Sen>";
  };
  const RobotSummary s = run_lockstep(emu, raw, 1000);
  CHECK(s.stop == StopReason::PosCorr);
  CHECK_EQUAL(51, k);  // 51 * 0.1 mm > 5 mm
  CHECK_FALSE(s.passed());
}

TEST(RsiEmulator, SilenceReachesTimeoutAtExactlyTheLateLimit) {
  RobotEmulatorConfig cfg;
  cfg.timeout = 100;
  RobotEmulator emu(cfg);
  const RobotSummary s = run_lockstep(emu, [](std::string_view) { return std::nullopt; }, 1000);
  CHECK(s.stop == StopReason::Timeout);
  CHECK_EQUAL(100U, s.counters.late);
  CHECK_EQUAL(100U, s.counters.cycles);
}

TEST(RsiEmulator, WrongSenTypeIsNotAnAnswer) {
  RobotEmulatorConfig cfg;
  cfg.sen_type = "GrindCell";  // robot expects another SENTYPE than the firmware's default ImFree
  RobotEmulator emu(cfg);
  VirtualRsiResponder fw(ResponderConfig{});
  const RobotSummary s = run_lockstep(emu, [&](std::string_view p) { return fw.answer(p); }, 1000);
  CHECK(s.stop == StopReason::Timeout);
  CHECK_EQUAL(100U, s.counters.wrong_type);
  ResponderConfig rc;
  CHECK(rc.link.sen_type.set("GrindCell"));
  RobotEmulator emu2(cfg);
  VirtualRsiResponder fw2(rc);
  CHECK(run_lockstep(emu2, [&](std::string_view p) { return fw2.answer(p); }, 1000).passed());
}

TEST(RsiEmulator, StaleIpocIsRejectedAndCountedLate) {
  RobotEmulator emu(RobotEmulatorConfig{});
  VirtualRsiResponder fw(ResponderConfig{});
  std::optional<std::string> previous;
  // A responder that is one cycle behind: always answers the previous packet.
  const RobotSummary s = run_lockstep(
      emu,
      [&](std::string_view p) {
        auto r = previous;
        previous = fw.answer(p);
        return r;
      },
      50);
  CHECK_EQUAL(49U, s.counters.stale_ipoc);
  CHECK_EQUAL(50U, s.counters.late);
  CHECK_FALSE(s.passed());
}

TEST(RsiEmulator, HoldonRepeatsTheLastIncrementWhenAReplyIsMissing) {
  for (bool holdon : {true, false}) {
    RobotEmulatorConfig cfg;
    cfg.holdon = holdon;
    RobotEmulator emu(cfg);
    VirtualRsiResponder fw(request_z(0.1));
    int k = 0;
    const RobotSummary s = run_lockstep(
        emu,
        [&](std::string_view p) -> std::optional<std::string> {
          auto r = fw.answer(p);  // the firmware counts it as sent ...
          return (++k % 10 == 0) ? std::nullopt : r;  // ... but every 10th reply is lost
        },
        20);
    CHECK_EQUAL(2U, s.counters.late);
    // 18 increments were received; HOLDON applies the last one again in each late cycle.
    DOUBLES_EQUAL(holdon ? 2.0 : 1.8, s.total_correction[2], 1e-9);
    CHECK_EQUAL(holdon ? 2U : 0U, s.counters.holdon_repeats);
  }
}

TEST(RsiEmulator, StopEndsTheMotion) {
  ResponderConfig rc;
  rc.stop_after = 25;
  RobotEmulator emu(RobotEmulatorConfig{});
  VirtualRsiResponder fw(rc);
  const RobotSummary s = run_lockstep(emu, [&](std::string_view p) { return fw.answer(p); }, 1000);
  CHECK(s.stop == StopReason::StopRequested);
  CHECK_EQUAL(25U, s.counters.cycles);
  CHECK(s.passed());
}

TEST(RsiEmulator, OldRsiGreetingIsNotAnswered) {
  RobotEmulatorConfig cfg;
  cfg.old_rsi_greeting = true;
  RobotEmulator emu(cfg);
  VirtualRsiResponder fw(ResponderConfig{});
  const RobotSummary s = run_lockstep(emu, [&](std::string_view p) { return fw.answer(p); }, 100);
  CHECK(s.passed());
  CHECK_EQUAL(0U, s.counters.stale_ipoc);
  CHECK_EQUAL(1U, fw.stats().link.greetings);
  CHECK_EQUAL(100U, fw.stats().link.accepted);
}

TEST(RsiEmulator, WrongPeerIsNotAnswered) {
  RobotEmulator emu(RobotEmulatorConfig{});
  VirtualRsiResponder fw(ResponderConfig{});
  CHECK_FALSE(fw.answer_from_stranger(emu.next_packet()).has_value());
  CHECK_EQUAL(1U, fw.stats().link.wrong_peer);
}

TEST(RsiEmulator, SenReaderIsStrict) {
  const char* good = "<Sen Type=\"ImFree\"><RKorr X=\"0.0000\" Y=\"0.0000\" Z=\"-0.0100\" A=\"0.0000\" B=\"0.0000\" C=\"0.0000\"/><IPOC>5</IPOC></Sen>";
  const auto r = read_sen(good);
  CHECK(r.has_value());
  DOUBLES_EQUAL(-0.01, (*r->rkorr)[2], 1e-12);
  CHECK(r->ipoc == "5");
  CHECK(read_sen(" <Sen Type=\"ImFree\">\n <RKorr X=\"0\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\" C=\"0\" />\n <Stop>1</Stop> <IPOC>5</IPOC>\n</Sen>")->stop);
  CHECK_FALSE(read_sen("<Sen Type=\"ImFree\"><RKorr X=\"1e-3\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\" C=\"0\"/><IPOC>5</IPOC></Sen>"));
  CHECK_FALSE(read_sen("<Sen Type=\"ImFree\"><RKorr X=\"0\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\"/><IPOC>5</IPOC></Sen>"));
  CHECK_FALSE(read_sen("<Sen Type=\"ImFree\"><RKorr X=\"0\" Y=\"0\" Z=\"0\" A=\"0\" B=\"0\" C=\"0\"/></Sen>"));
  CHECK_FALSE(read_sen("<Sen Type=\"ImFree\"><IPOC>5</IPOC>"));
  CHECK_FALSE(read_sen("<Sen Type=\"ImFree\"><IPOC>5</IPC></Sen>"));
}

TEST(RsiEmulator, TwelveMillisecondIpoCycle) {
  RobotEmulatorConfig cfg;
  cfg.cycle_s = 0.012;  // #IPO
  cfg.t_pos_s = 0.012;
  RobotEmulator emu(cfg);
  VirtualRsiResponder fw(request_z(0.03));
  const RobotSummary s = run_lockstep(emu, [&](std::string_view p) { return fw.answer(p); }, 10);
  CHECK(s.passed());
  CHECK_EQUAL(4208862U + 10U * 12U, emu.ipoc());
  DOUBLES_EQUAL(0.3, s.total_correction[2], 1e-9);
  CHECK(emu.next_packet().find("<IPOC>4208982</IPOC>") != std::string::npos);
}

TEST(RsiEmulator, SenReaderRefusesOversizeReplies) {
  std::string big = "<Sen Type=\"ImFree\"><IPOC>5</IPOC>";
  big += std::string(1100, ' ');
  big += "</Sen>";
  CHECK_FALSE(read_sen(big));
}
