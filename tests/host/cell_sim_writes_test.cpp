// Scenario-driven writes and commands of `beltforce sim cell` (docs/cell-simulation.md, "Timed
// writes and commands"): they reach the runtime's CANopen node as a PLC's SDO downloads, and the
// tests look at what a user sees: the force the trace shows, the node's answers in the summary.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/app/cell_state_machine.hpp"
#include "host-tools/lib/cell_sim/cell_run.hpp"
#include "host-tools/lib/cell_sim/report.hpp"
#include "host-tools/lib/cell_sim/scenario.hpp"
#include "tests/host/run_command.hpp"
#include "tests/host/scratch_dir.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::cellsim;

namespace {

const std::string kScenarios = std::string(BF_SOURCE_DIR) + "/host-tools/scenarios";
constexpr int kIdle = static_cast<int>(bf::app::CellState::Idle);
constexpr int kApproach = static_cast<int>(bf::app::CellState::Approach);
constexpr int kForce = static_cast<int>(bf::app::CellState::Force);
constexpr int kRetract = static_cast<int>(bf::app::CellState::Retract);

struct Row {
  double t, f_ref, f_meas;
  int state;
};

// trace-*.csv as written: t_s, s_mm, state, f_ref_n, f_meas_n, ... (by header name, not position).
std::vector<Row> read_trace(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    std::string h;
    while (std::getline(ss, h, ',')) head.push_back(h);
  }
  auto col = [&](const char* name) {
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == name) return i;
    FAIL(("no column " + std::string(name) + " in " + path).c_str());
    return std::size_t{0};
  };
  const std::size_t ct = col("t_s"), cs = col("state"), cr = col("f_ref_n"), cm = col("f_meas_n");
  (void)col("f_true_n");
  (void)col("fault");
  std::vector<Row> rows;
  while (std::getline(f, line)) {
    std::vector<std::string> v;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) v.push_back(x);
    rows.push_back({std::stod(v[ct]), std::stod(v[cr]), std::stod(v[cm]), std::stoi(v[cs])});
  }
  return rows;
}

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The default scenario (one controller) with extra lines, parsed as a file beside the profiles.
Scenario default_with(const std::string& extra) {
  return parse_scenario(read_file(kScenarios + "/default.scn") + "controllers = dual\n" + extra, "t.scn", kScenarios);
}

RunResult run_one(const Scenario& sc) { return run_cell(sc, BladeProfile::load(sc.profile_path), {"dual", "dual", true}); }

std::string error_of(const std::string& extra) {
  try {
    default_with(extra);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

// The first cycle at or after t0 in `state`, or -1.
double first_in(const std::vector<CycleRecord>& tr, double t0, int state) {
  for (const auto& c : tr)
    if (c.t >= t0 - 1e-9 && c.state == state) return c.t;
  return -1;
}

}  // namespace

TEST_GROUP(CellSimWrites){};

// The "done when": the shipped scenario, run as a user runs it; F_ref written to 20 N
// over CAN at 2.0 s; the measured force over the last second of the pass (in FORCE) is 20 N
// +-0.5 N, computed here from the trace CSV alone.
TEST(CellSimWrites, FrefChangeScenarioSettlesAtTheNewReference) {
  bf::testing::ScratchDir dir("fref_change");
  CHECK(dir.ok());
  const auto r = bf::testing::run_tool("beltforce sim cell --scenario " + kScenarios + "/fref-change.scn --out " + dir.path());
  CHECK_EQUAL_TEXT(0, r.status, r.output.c_str());
  const std::vector<Row> tr = read_trace(dir / "trace-dual-sg.csv");
  CHECK(!tr.empty());

  // Before the write the cell holds 15 N; within two cycles of 2.0 s the reference moves.
  double t_move = -1;
  for (const auto& c : tr) {
    if (c.t < 1.999) {
      if (c.state == kForce && c.t > 1.5) DOUBLES_EQUAL(15.0, c.f_ref, 1e-9);
    } else if (t_move < 0 && c.f_ref > 15.0) {
      t_move = c.t;
    }
  }
  CHECK_TEXT(t_move >= 2.0 - 1e-9 && t_move <= 2.0 + 0.0081, ("reference moved at " + std::to_string(t_move)).c_str());

  // The pass's last second: the last 1 s of cycles in FORCE (the retract at the feed's end follows).
  double t_end = -1;
  for (const auto& c : tr)
    if (c.state == kForce) t_end = c.t;
  CHECK(t_end > 2.0 + 2.0);  // at least 2 s between the write and the start of the last second
  double sum = 0;
  int n = 0;
  for (const auto& c : tr)
    if (c.state == kForce && c.t > t_end - 1.0 + 1e-9) {
      sum += c.f_meas;
      ++n;
      DOUBLES_EQUAL(20.0, c.f_ref, 1e-9);
    }
  CHECK_EQUAL(250, n);  // 1 s of 4 ms cycles
  const double mean = sum / n;
  CHECK_TEXT(std::fabs(mean - 20.0) <= 0.5, ("mean over the last second " + std::to_string(mean)).c_str());

  // The summary (file and stdout) lists the write as accepted, no refusal, and the same figure.
  const std::string summary = read_file(dir / "summary.md");
  STRCMP_CONTAINS("param_write cell.f_ref_n 20 | 0x2200:00 | accepted", summary.c_str());
  STRCMP_CONTAINS("Refused: none.", summary.c_str());
  char fig[64];
  std::snprintf(fig, sizeof fig, "| %.3f | 20.000 |", mean);
  STRCMP_CONTAINS(fig, summary.c_str());
  STRCMP_CONTAINS(fig, r.output.c_str());
}

// A not-live row (control.mode) written while the cell is correcting is refused with 0x08000022,
// listed as refused, and changes nothing: the run is the run without it. The same write in IDLE
// (before the approach) is accepted.
TEST(CellSimWrites, NotLiveWriteWhileCorrectingIsRefusedAndListed) {
  const RunResult plain = run_one(default_with(""));
  const Scenario sc = default_with("param_write = 0.0 control.mode 2\nparam_write = 2.0 control.mode 0\n");
  const RunResult res = run_one(sc);
  CHECK_EQUAL(2u, res.actions.size());
  CHECK(res.actions[0].accepted);
  CHECK(!res.actions[1].accepted);
  CHECK_EQUAL(0x08000022u, res.actions[1].abort_code);
  STRCMP_EQUAL("0x2103:00", res.actions[1].address.c_str());
  DOUBLES_EQUAL(2.0, res.actions[1].t_s, 0.0021);
  CHECK_EQUAL(plain.trace.size(), res.trace.size());
  for (std::size_t i = 0; i < res.trace.size(); ++i) DOUBLES_EQUAL(plain.trace[i].f_meas, res.trace[i].f_meas, 0);

  bf::testing::ScratchDir dir("notlive");
  const std::string summary = write_report(sc, {res}, dir.path());
  STRCMP_CONTAINS("Refused (1):", summary.c_str());
  STRCMP_CONTAINS("t.scn:", summary.c_str());
  STRCMP_CONTAINS("param_write control.mode 0 refused, abort 0x08000022: data cannot be transferred or stored because of the present device state",
                  summary.c_str());
}

// Out of the row's range (cell.f_ref_n is 0 .. 1000 N): refused with the range aborts; above the
// working range: the cross-field rule's abort; the reference the trace shows stays 15 N.
TEST(CellSimWrites, OutOfRangeWriteIsRefusedWithTheRangeAbort) {
  const Scenario sc = default_with("param_write = 2.0 cell.f_ref_n 2000 N\nparam_write = 2.5 cell.f_ref_n -1\n"
                                   "param_write = 3.0 cell.f_ref_n 40\n");
  const RunResult res = run_one(sc);
  CHECK_EQUAL(3u, res.actions.size());
  CHECK(!res.actions[2].accepted);  // in the row's range, outside the working range (0 .. 30 N)
  CHECK_EQUAL(0x06040043u, res.actions[2].abort_code);
  CHECK(!res.actions[0].accepted);
  CHECK_EQUAL(0x06090031u, res.actions[0].abort_code);  // value of parameter written too high
  CHECK(!res.actions[1].accepted);
  CHECK_EQUAL(0x06090032u, res.actions[1].abort_code);  // too low
  for (const auto& c : res.trace)
    if (c.state == kForce && c.t > 1.5) DOUBLES_EQUAL(15.0, c.f_ref, 1e-9);
  bf::testing::ScratchDir dir("range");
  const std::string summary = write_report(sc, {res}, dir.path());
  STRCMP_CONTAINS("abort 0x06090031: value of parameter written too high", summary.c_str());
  STRCMP_CONTAINS("abort 0x06090032: value of parameter written too low", summary.c_str());
}

// A command timeline: retract mid-feed, approach again; the trace follows each within a cycle,
// and the program's own retract at the end (the cell is then in FORCE again) still works.
TEST(CellSimWrites, CommandTimelineDrivesTheStateMachine) {
  const RunResult res = run_one(default_with("command = 2.5 retract\ncommand = 3.2 approach\n"));
  CHECK_EQUAL(2u, res.actions.size());
  CHECK(res.actions[0].accepted);
  CHECK(res.actions[1].accepted);
  STRCMP_EQUAL("0x2012:00", res.actions[0].address.c_str());
  STRCMP_EQUAL("0x2011:00", res.actions[1].address.c_str());
  const auto& tr = res.trace;
  for (const auto& c : tr)
    if (c.t > 1.6 && c.t < 2.5 - 1e-6) CHECK_EQUAL(kForce, c.state);  // in FORCE up to the retract
  DOUBLES_EQUAL(2.5, first_in(tr, 2.49, kRetract), 0.0081);      // RETRACT within two cycles
  const double idle = first_in(tr, 2.5, kIdle);
  CHECK(idle > 2.5 && idle < 3.2);                                // backed off and stopped before 3.2 s
  DOUBLES_EQUAL(3.2, first_in(tr, idle, kApproach), 0.0081);     // APPROACH on the command
  const double force = first_in(tr, 3.2, kForce);
  CHECK(force > 3.2 && force < 4.0);                              // contact again
  CHECK(res.metrics.completed);
  CHECK_EQUAL(0, res.metrics.fault_count);
}

// A scenario line is refused by FILE:LINE: key like every other key.
TEST(CellSimWrites, BadLinesAreRefusedByLineAndKey) {
  const std::string base = read_file(kScenarios + "/default.scn");
  const int last = static_cast<int>(std::count(base.begin(), base.end(), '\n')) + 2;  // after "controllers = dual"
  const std::string at = "t.scn:" + std::to_string(last) + ": key '";
  STRCMP_CONTAINS((at + "param_write': unknown parameter 'cell.f_ref'").c_str(), error_of("param_write = 2 cell.f_ref 20\n").c_str());
  STRCMP_CONTAINS((at + "param_write': cell.f_ref_n: not a number: '20x'").c_str(), error_of("param_write = 2 cell.f_ref_n 20x\n").c_str());
  STRCMP_CONTAINS((at + "param_write': time 'two' is not a number").c_str(), error_of("param_write = two cell.f_ref_n 20\n").c_str());
  STRCMP_CONTAINS((at + "param_write': time -1 s is negative").c_str(), error_of("param_write = -1 cell.f_ref_n 20\n").c_str());
  STRCMP_CONTAINS((at + "param_write': expected 'TIME NAME VALUE'").c_str(), error_of("param_write = 2 cell.f_ref_n\n").c_str());
  STRCMP_CONTAINS((at + "command': unknown command 'stop'").c_str(), error_of("command = 5 stop\n").c_str());
  STRCMP_CONTAINS((at + "command': time -0.5 s is negative").c_str(), error_of("command = -0.5 retract\n").c_str());
  STRCMP_CONTAINS("needs model = firmware", error_of("command = 5 retract\nmodel = direct\n").c_str());
  // Repeatable, kept in time order; a unit after the value must be the row's own.
  const Scenario sc = default_with("command = 5 retract\nparam_write = 2 cell.f_ref_n 20 N\nparam_write = 2 control.kp0 0.2\n");
  CHECK_EQUAL(3u, sc.actions.size());
  STRCMP_EQUAL("cell.f_ref_n", sc.actions[0].name.c_str());
  STRCMP_EQUAL("control.kp0", sc.actions[1].name.c_str());
  STRCMP_EQUAL("cmd.retract", sc.actions[2].name.c_str());
  CHECK((std::vector<std::uint8_t>{0, 0, 20, 0}) == sc.actions[0].bytes);  // 20 N in Q15.16, little-endian
  STRCMP_CONTAINS("not a number", error_of("param_write = 2 cell.f_ref_n 20 mm\n").c_str());
}

// control.pass_learning written over CAN before the first pass, three passes over one blade
// (the default pass: deviation, path error, noise): the first pass is the same as without it (it
// only learns), the third has a smaller force error; cmd.forget_path in the middle of the second
// pass leaves the third with nothing learnt (it only learns again).
TEST(CellSimWrites, PassLearningWrittenOverCanCutsTheErrorOfTheThirdPass) {
  const RunResult off = run_one(default_with("passes = 3\n"));
  const RunResult on = run_one(default_with("passes = 3\nparam_write = 0 control.pass_learning 1\n"));
  CHECK_EQUAL(3u, off.pass_rms.size());
  CHECK_EQUAL(3u, on.pass_rms.size());
  CHECK_TRUE(on.actions.at(0).accepted);
  DOUBLES_EQUAL(off.pass_rms[0], on.pass_rms[0], 1e-12);
  std::printf("\n[sim] default.scn, 3 passes, RMS err N per pass: learning off %.3f %.3f %.3f, on %.3f %.3f %.3f\n",
              off.pass_rms[0], off.pass_rms[1], off.pass_rms[2], on.pass_rms[0], on.pass_rms[1], on.pass_rms[2]);
  CHECK_TRUE(on.pass_rms[2] < 0.85 * off.pass_rms[2]);
  // the passes last about as long as the last one: 1.5 of it is in the second pass's FORCE
  const RunResult forgot = run_one(default_with("passes = 3\nparam_write = 0 control.pass_learning 1\ncommand = " +
                                                std::to_string(1.5 * on.metrics.sim_s) + " forget_path\n"));
  CHECK_TRUE(forgot.actions.at(1).accepted);
  CHECK_TRUE(forgot.pass_rms[2] > 0.95 * off.pass_rms[2]);
}
