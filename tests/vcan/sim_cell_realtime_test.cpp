// `beltforce sim cell --realtime` end to end on a real vcan (issue 7): beltforced as a child
// process of the CLI, the robot emulator over UDP at the 12 ms cycle, the ATI emulator and the
// PLC on vcan0, one short pass (host-tools/scenarios/realtime-short.scn: 3 s of grinding at 15 N).
//
// What is asserted, and why these tolerances: the cell must reach FORCE, finish the pass and
// retract; beltforced must exit 0 after the robot's final <Stop>, with no latched fault and no
// RSI packet refused, no SDO command refused. The force during the feed (beltforced's compensated force from its TPDO1)
// must stay inside 15 +- 3 N with an RMS error <= 1.5 N: lockstep gives 13.5-16.8 N and 0.77 N
// RMS for this scenario, real time in the TCG VM adds late cycles and a TPDO period of lag (one
// run: 0.8 N). A broken loop (sign, stale or missing samples, a fault retract) misses both by far.
// Timing is printed, never asserted (--relaxed-limits: the VM is emulated).
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "tests/vcan/vcan_env.hpp"

#include <CppUTest/TestHarness.h>

namespace {
std::map<std::string, std::string> read_keyvalues(const std::string& path) {
  std::map<std::string, std::string> kv;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return kv;
}
}  // namespace

TEST_GROUP(SimCellRealtime) {
  std::string ifname;
  void setup() override { ifname = bf::vcan_test::interface_or_fail(); }
};

TEST(SimCellRealtime, ShortPassAgainstBeltforcedHoldsTheForce) {
  const std::string out = "/tmp/bf_sim_cell_rt_" + std::to_string(getpid());
  bf::vcan_test::Child cli({std::string(BF_BIN_DIR) + "/beltforce", "sim", "cell", "--realtime", "--can", ifname,
                            "--relaxed-limits", "--quiet", "--scenario",
                            std::string(BF_SOURCE_DIR) + "/host-tools/scenarios/realtime-short.scn", "--out", out});
  std::string line, log;
  while (cli.read_line(line, 60000)) log += line + "\n";
  const int rc = cli.wait();
  std::printf("\n%s", log.substr(log.find("## Real time") == std::string::npos ? 0 : log.find("## Real time")).c_str());
  LONGS_EQUAL_TEXT(0, rc, log.c_str());
  auto kv = read_keyvalues(out + "/realtime.txt");
  const std::string k = "dual-sg.";
  CHECK_TEXT(!kv.empty(), ("no " + out + "/realtime.txt\n" + log).c_str());
  STRCMP_EQUAL("1", kv[k + "reached_force"].c_str());
  STRCMP_EQUAL("1", kv[k + "completed"].c_str());
  STRCMP_EQUAL("0", kv[k + "beltforced_exit"].c_str());
  STRCMP_EQUAL("0", kv[k + "latched_fault"].c_str());
  // The robot honours the final <Stop>1</Stop> ("stop requested by the sensor") unless that reply
  // came late (then it is a stale IPOC and the runner ends the robot: "completed"); never a stop
  // by RSI Timeout or POSCORR.
  const std::string stop = kv[k + "robot_stop"];
  CHECK_TEXT(stop == "stop requested by the sensor" || stop == "completed", stop.c_str());
  STRCMP_EQUAL("0", kv[k + "rsi_missing_ipoc"].c_str());
  STRCMP_EQUAL("0", kv[k + "sdo_aborts"].c_str());                // enable, approach, retract accepted
  CHECK(std::stoul(kv[k + "tpdo1"]) > 100);
  const double lo = std::stod(kv[k + "band_min_n"]), hi = std::stod(kv[k + "band_max_n"]);
  const double rms = std::stod(kv[k + "rms_error_n"]);
  const double late = std::stod(kv[k + "robot_late"]), cycles = std::stod(kv[k + "robot_cycles"]);
  std::printf("  force band %.2f-%.2f N, RMS error %.3f N (tolerance: 12-18 N, <= 1.5 N); %.0f of %.0f cycles late\n", lo, hi,
              rms, late, cycles);
  // A late cycle is a lost correction (HOLDON=0): the band then says how slow the emulated machine
  // was, not how the controller works. Above 10 % late cycles (4 ms in TCG: 20-45 %) the force
  // tolerance is not asserted, and the test says so; at 12 ms the VM has < 1 %.
  if (late > 0.10 * cycles) {
    std::printf("  NOT ASSERTED: the force band (the VM was too slow: %.0f %% of the cycles late)\n", 100.0 * late / cycles);
  } else {
    CHECK_TEXT(lo >= 12.0 && hi <= 18.0, log.c_str());
    CHECK_TEXT(rms <= 1.5, log.c_str());
  }
  struct stat st{};
  CHECK(stat((out + "/trace-dual-sg.csv").c_str(), &st) == 0 && st.st_size > 1000);
  CHECK(stat((out + "/summary.md").c_str(), &st) == 0);
  bf::vcan_test::run("rm -rf '" + out + "'");
}
