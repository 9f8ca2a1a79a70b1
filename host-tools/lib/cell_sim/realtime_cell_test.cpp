// The real-time cell where it cannot run (no CAN interface: this CI host's kernel has none): the
// CLI refuses with exit 3 and names the VM command; the library throws before starting anything.
// The run itself needs vcan: tests/vcan/sim_cell_realtime_test.cpp (in the VM).
#include <sys/wait.h>

#include <cstdio>
#include <string>

#include "host-tools/lib/cell_sim/realtime_cell.hpp"
#include "host-tools/lib/cell_sim/scenario.hpp"

#include <CppUTest/TestHarness.h>

namespace {
int run_cli(const std::string& cmd, std::string& out) {
  out.clear();
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
}  // namespace

TEST_GROUP(SimCellRealtimeRefusal){};

TEST(SimCellRealtimeRefusal, NoCanInterfaceExitsThreeAndPointsToTheVm) {
  std::string out;
  const int rc = run_cli(std::string(BF_BIN_DIR) + "/beltforce sim cell --realtime --can bfnocan9 --out /tmp/bf_rt_refusal", out);
  LONGS_EQUAL_TEXT(3, rc, out.c_str());
  STRCMP_CONTAINS("no CAN interface 'bfnocan9'", out.c_str());
  STRCMP_CONTAINS("tests/vm/vcan-run.sh", out.c_str());
}

TEST(SimCellRealtimeRefusal, MissingBeltforcedExitsThree) {
  std::string out;
  // "lo" exists everywhere; the refusal must come from the daemon path before any CAN use
  const int rc = run_cli(std::string(BF_BIN_DIR) + "/beltforce sim cell --realtime --can lo --beltforced /nonexistent/beltforced", out);
  LONGS_EQUAL_TEXT(3, rc, out.c_str());
  STRCMP_CONTAINS("no beltforced at '/nonexistent/beltforced'", out.c_str());
}

TEST(SimCellRealtimeRefusal, LibraryThrowsWithoutTheInterface) {
  const bf::cellsim::Scenario sc = bf::cellsim::load_scenario(std::string(BF_SOURCE_DIR) + "/host-tools/scenarios/realtime-short.scn");
  const bf::cellsim::BladeProfile profile = bf::cellsim::BladeProfile::load(sc.profile_path);
  bf::cellsim::RealtimeOptions o;
  o.can_interface = "bfnocan9";
  bf::cellsim::RealtimeFacts f;
  try {
    const bf::cellsim::ControllerChoice dual{"dual", "dual", true};  // not controllers_of: its static label map reads as a leak
    bf::cellsim::run_cell_realtime(sc, profile, dual, o, f);
    FAIL("no exception");
  } catch (const bf::cellsim::RealtimeError& e) {
    STRCMP_CONTAINS("no CAN interface", e.what());
  }
}

TEST(SimCellRealtimeRefusal, RtPriorityOutOfRangeIsAUsageError) {
  std::string out;
  LONGS_EQUAL(2, run_cli(std::string(BF_BIN_DIR) + "/beltforce sim cell --realtime --rt-priority 95", out));
  STRCMP_CONTAINS("expected 0..89", out.c_str());
}
