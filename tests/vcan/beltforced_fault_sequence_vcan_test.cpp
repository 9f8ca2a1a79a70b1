// The scripted fault sequence (docs/fault-sequence.md) against beltforced on a real vcan: each
// step is one `beltforce sim cell --realtime` pass (beltforced a child of the CLI, the ATI and KUKA
// emulators, the PLC on the bus), the fault injected 1 s after the PLC saw FORCE (`--fault-after
// 1.0 KIND`). The CLI reports the step as the PLC (TPDO2, EMCY, SDO answers) and the robot (its
// position after FAULT) saw it; the test compares that row with the table in the docs, which is
// the specification (read from the file), and prints it.
//
// A pass in which the cell faulted before the injection (a loaded emulator starving the sensor
// emulator: 101 from the start) reports no step: it is run again, at most 3 times in all.
#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include "tests/common/fault_sequence_spec.hpp"
#include "tests/vcan/vcan_env.hpp"

#include <CppUTest/TestHarness.h>

namespace {


struct StepResult {
  std::string step, fault, reaction, log;
};

// One pass with the fault; an empty step when the CLI reported none (see above).
StepResult run_step(const std::string& ifname, const std::string& kind, int attempt) {
  StepResult r;
  const std::string out = "/tmp/bf_fault_seq_" + std::to_string(getpid()) + "_" + kind + "_" + std::to_string(attempt);
  constexpr int kDeadlineMs = 150000;
  bf::vcan_test::Child cli({std::string(BF_BIN_DIR) + "/beltforce", "sim", "cell", "--realtime", "--can", ifname, "--relaxed-limits",
                            "--quiet", "--scenario", std::string(BF_SOURCE_DIR) + "/host-tools/scenarios/realtime-short.scn",
                            "--fault-after", "1.0", kind, "--out", out},
                           kDeadlineMs);
  cli.waiting_for("`beltforce sim cell --realtime --fault-after 1.0 " + kind + "` to finish its pass");
  std::string line;
  while (cli.read_line(line, kDeadlineMs)) r.log += line + "\n";
  cli.wait();
  if (cli.timed_out()) FAIL(cli.timeout_report().c_str());
  const auto kv = bf::vcan_test::read_keyvalues(out + "/realtime.txt");
  auto get = [&](const std::string& k) {
    const auto it = kv.find("dual-sg." + k);
    return it == kv.end() ? std::string() : it->second;
  };
  r.step = get("fault_step");
  r.fault = get("fault_seen");
  r.reaction = get("fault_reaction");
  bf::vcan_test::run("rm -rf '" + out + "'");
  return r;
}

void check_step(const std::string& ifname, const std::string& kind, const std::string& step) {
  const auto table = bf::testspec::fault_sequence_spec(std::string(BF_SOURCE_DIR) + "/docs/fault-sequence.md");
  const auto want = table.find(step);
  CHECK_TEXT(want != table.end(), ("docs/fault-sequence.md has no row '" + step + "'").c_str());
  StepResult r;
  std::string logs;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    r = run_step(ifname, kind, attempt);
    if (!r.step.empty()) break;
    std::printf("\n  [%s] pass %d: no step reported (a FAULT before the injection?): again", kind.c_str(), attempt);
    logs += r.log;
  }
  CHECK_TEXT(!r.step.empty(), ("3 passes without the " + kind + " step:\n" + logs).c_str());
  std::printf("\n  | %s | %s | %s | (beltforced, vcan)", r.step.c_str(), r.fault.c_str(), r.reaction.c_str());
  STRCMP_EQUAL(step.c_str(), r.step.c_str());
  STRCMP_EQUAL_TEXT(want->second.fault.c_str(), r.fault.c_str(), r.log.c_str());
  STRCMP_EQUAL_TEXT(want->second.reaction.c_str(), r.reaction.c_str(), r.log.c_str());
}

}  // namespace

TEST_GROUP(BeltforcedFaultSequence) {
  std::string ifname;
  void setup() override { ifname = bf::vcan_test::interface_or_fail(); }
};

TEST(BeltforcedFaultSequence, SensorSilent) { check_step(ifname, "sensor-silent", "sensor silent"); }
TEST(BeltforcedFaultSequence, CanBusOff) { check_step(ifname, "can-bus-off", "CAN bus-off"); }
TEST(BeltforcedFaultSequence, AtiSaturation) { check_step(ifname, "saturate", "ATI saturation"); }
TEST(BeltforcedFaultSequence, RsiLoss) { check_step(ifname, "rsi-loss", "RSI loss"); }
TEST(BeltforcedFaultSequence, RefusedWrite) { check_step(ifname, "refused-write", "refused write"); }
