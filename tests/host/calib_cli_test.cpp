// `beltforce calib` as a black box: simulate a CSV, identify from it, write the parameter file;
// bad input gives exit 1 and a message naming the line, usage errors exit 2.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "host-tools/lib/calib/param_file.hpp"
#include "host-tools/lib/calib/simulate.hpp"
#include "tests/host/run_command.hpp"
#include "tests/host/scratch_dir.hpp"

#include <CppUTest/TestHarness.h>

namespace {

int run_beltforce(const std::string& args, std::string& out) {
  const auto r = bf::testing::run_tool("beltforce " + args);
  out = r.output;
  return r.status;
}

int beltforce(const std::string& args, std::string& out) { return run_beltforce("calib " + args, out); }

bool has(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_GROUP(CalibCli) {
  bf::testing::ScratchDir scratch{"calib_cli"};
  std::string dir = scratch.path();
  void setup() override { CHECK(scratch.ok()); }
};

TEST(CalibCli, SimulateIdentifyAndWriteParameters) {
  std::string out;
  CHECK_EQUAL(0, beltforce("--simulate 20 --noise 0.1 --out " + dir + "/poses.csv", out));
  CHECK_EQUAL(0, beltforce("--csv " + dir + "/poses.csv --out " + dir + "/params.txt", out));
  CHECK(has(out, "20 static poses"));
  CHECK(has(out, "| tool weight g |"));
  CHECK(has(out, "F normal (belt z)"));
  CHECK(has(out, "pose set: well conditioned"));
  std::ifstream in(dir + "/params.txt");
  const bf::calib::GravityParams p = bf::calib::read_param_file(in);
  const bf::calib::GravityParams t = bf::calib::demo_params();
  CHECK(std::abs(p.weight_n - t.weight_n) < 0.005 * t.weight_n);
  CHECK((p.cog_mm - t.cog_mm).cwiseAbs().maxCoeff() < 1.0);
  // The printed `beltforce param` command line loads them into the (simulated) device.
  const std::string key = "beltforce param --can IF ";
  const auto at = out.find(key);
  CHECK(at != std::string::npos);
  std::string sets = out.substr(at + key.size(), out.find('\n', at) - at - key.size());
  CHECK(sets.size() > 10 && sets.substr(sets.size() - 10) == " then save");
  sets.resize(sets.size() - 10);
  std::string dev;
  CHECK_EQUAL(0, run_beltforce("param --sim " + sets + " then get gravity.weight_n gravity.cog_mm", dev));
  const auto w = dev.find("gravity.weight_n = ");
  CHECK(w != std::string::npos);
  DOUBLES_EQUAL(p.weight_n, std::atof(dev.c_str() + w + 19), 1e-4);  // the device holds what calib found
}

TEST(CalibCli, NarrowPosesPrintAdvice) {
  std::string out;
  CHECK_EQUAL(0, beltforce("--simulate 20 --a-range 8 --b-range 8 --c-range 8 --out " + dir + "/poses.csv", out));
  CHECK_EQUAL(0, beltforce("--csv " + dir + "/poses.csv", out));
  CHECK(has(out, "advice: pose set poorly conditioned"));
}

TEST(CalibCli, BadCsvFailsNamingTheLine) {
  std::ofstream(dir + "/bad.csv") << "A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n1,2,3,4,5,6,7,8,9\n1,2,3,4,5,x,7,8,9\n";
  std::string out;
  CHECK_EQUAL(1, beltforce("--csv " + dir + "/bad.csv", out));
  CHECK(has(out, "bad.csv: line 3, column 'Fz': 'x' is not a decimal number"));
}

// Issue 14: a zero drift of 20,000 N (outside the table's +-10,000) exited 0 and was written.
TEST(CalibCli, OutOfRangeResultsWriteNothingAndFail) {
  std::string out;
  CHECK_EQUAL(0, beltforce("--simulate 12 --noise 0.05 --out " + dir + "/poses.csv", out));
  // add 20,000 N to every Fx: the identified zero drift fx becomes ~20,000 N
  std::ifstream in(dir + "/poses.csv");
  std::ofstream shifted(dir + "/shifted.csv");
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      shifted << line << "\n";  // X,Y,Z,A,B,C,Fx,...
      header = false;
      continue;
    }
    std::stringstream ss(line);
    std::string cell;
    for (int k = 0; std::getline(ss, cell, ','); ++k) shifted << (k ? "," : "") << (k == 6 ? std::to_string(std::atof(cell.c_str()) + 20000.0) : cell);
    shifted << "\n";
  }
  shifted.close();
  CHECK_EQUAL(1, beltforce("--csv " + dir + "/shifted.csv --out " + dir + "/p.txt", out));
  CHECK_TEXT(has(out, "error: gravity.zero[0] = 2"), out.c_str());
  CHECK(has(out, "is outside -10000..10000"));
  CHECK(has(out, "nothing written"));
  CHECK(!has(out, "beltforce param --can"));
  CHECK(!std::ifstream(dir + "/p.txt").good());
}

// The load line carries what was identified, the frames only when given (a pasted line must not
// zero a device's taught belt frame).
TEST(CalibCli, TheLoadLineCarriesTheFramesOnlyWhenGiven) {
  std::string out;
  CHECK_EQUAL(0, beltforce("--simulate 20 --noise 0.1 --out " + dir + "/poses.csv", out));
  CHECK_EQUAL(0, beltforce("--csv " + dir + "/poses.csv --out " + dir + "/a.txt", out));
  CHECK(has(out, "set gravity.zero "));
  CHECK(!has(out, "belt.abc_deg 0"));
  CHECK(!has(out, "set gravity.sensor_abc_deg"));
  CHECK(has(out, "not in it: not given here"));
  CHECK_EQUAL(0, beltforce("--csv " + dir + "/poses.csv --belt-abc 0,30,0 --out " + dir + "/b.txt", out));
  CHECK(has(out, "set belt.abc_deg 0.000000,30.000000,0.000000"));
  CHECK(!has(out, "set gravity.sensor_abc_deg"));
}

TEST(CalibCli, UsageErrors) {
  std::string out;
  CHECK_EQUAL(2, beltforce("", out));
  CHECK_EQUAL(2, beltforce("--frobnicate", out));
  CHECK(has(out, "unknown argument '--frobnicate'"));
  CHECK_EQUAL(0, beltforce("--help", out));
  CHECK(has(out, "usage: beltforce calib --csv FILE"));
  CHECK_EQUAL(2, beltforce("--simulate many", out));
  CHECK_EQUAL(2, beltforce("--csv", out));
  CHECK(has(out, "missing value after --csv"));
  CHECK_EQUAL(2, beltforce("--csv x.csv --cond-warn abc", out));
  CHECK(has(out, "--cond-warn wants a decimal number, got 'abc'"));  // was: "stod"
  CHECK_EQUAL(2, beltforce("--csv x.csv --belt-abc 0,1e6,0", out));
  CHECK(has(out, "angles are within +-360 deg"));
}
