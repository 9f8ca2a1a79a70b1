// `beltforce calib` as a black box: simulate a CSV, identify from it, write the parameter file;
// bad input gives exit 1 and a message naming the line, usage errors exit 2.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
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

// Issue 14, part 4: the joint fit is the default, says so, prints a std dev beside each parameter
// and suggests next poses; --fit linear is the plain fit, without std devs.
TEST(CalibCli, JointFitByDefaultWithStdDevsAndNextPoses) {
  std::string out;
  CHECK_EQUAL(0, beltforce("--simulate 20 --noise 0.1 --out " + dir + "/poses.csv", out));
  CHECK_EQUAL(0, beltforce("--csv " + dir + "/poses.csv", out));
  CHECK_TEXT(has(out, "fit: joint (weighted non-linear least squares of forces and torques"), out.c_str());
  CHECK(has(out, "converged"));
  CHECK(has(out, "weights: force sigma 0.1"));  // estimated: 0.11 N for this seed
  CHECK(has(out, "| parameter | value | std dev | unit |"));
  // base tilt phi: value, then its std dev in degrees (a few hundredths for this set)
  const auto at = out.find("| base tilt phi (about X) | ");
  CHECK(at != std::string::npos);
  double value = 0, sd = 0;
  CHECK_EQUAL(2, std::sscanf(out.c_str() + at, "| base tilt phi (about X) | %lf | %lf | deg |", &value, &sd));
  CHECK(sd > 0.002 && sd < 0.05);
  CHECK(std::fabs(value - 1.5) < 4 * sd);
  CHECK(has(out, "next poses: the largest relative std dev is "));
  CHECK(has(out, "-> std dev "));
  CHECK(has(out, "outlier test (leave-one-out residuals, 5 robust sigmas"));
  CHECK(!has(out, "warning:"));

  CHECK_EQUAL(0, beltforce("--csv " + dir + "/poses.csv --fit linear --suggest 0", out));
  CHECK(has(out, "fit: linear (two-stage linear least squares"));
  CHECK(has(out, " | - | deg |"));
  CHECK(!has(out, "next poses:"));

  CHECK_EQUAL(0, beltforce("--csv " + dir + "/poses.csv --suggest 1", out));
  const auto np = out.find("next poses:");
  CHECK(np != std::string::npos);
  std::size_t lines = 0;
  for (std::size_t p = out.find("-> std dev", np); p != std::string::npos; p = out.find("-> std dev", p + 1)) ++lines;
  CHECK_EQUAL(1u, lines);
}

// One corrupted pose in a simulated CSV: the warning names its line.
TEST(CalibCli, OutlierPoseIsNamedByItsLine) {
  std::string out;
  CHECK_EQUAL(0, beltforce("--simulate 20 --noise 0.1 --out " + dir + "/poses.csv", out));
  std::ifstream in(dir + "/poses.csv");
  std::ofstream bad(dir + "/bad.csv");
  std::string line;
  int line_no = 0, data = 0, corrupted = 0;
  bool header = true;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#' || header) {
      if (!line.empty() && line[0] != '#') header = false;
      bad << line << "\n";
      continue;
    }
    if (++data == 9) {  // Fz (column 8) 2 N off
      corrupted = line_no;
      std::stringstream ss(line);
      std::string cell;
      for (int k = 0; std::getline(ss, cell, ','); ++k)
        bad << (k ? "," : "") << (k == 8 ? std::to_string(std::atof(cell.c_str()) + 2.0) : cell);
      bad << "\n";
    } else {
      bad << line << "\n";
    }
  }
  bad.close();
  CHECK(corrupted > 0);
  CHECK_EQUAL(0, beltforce("--csv " + dir + "/bad.csv", out));
  const std::string expect = "bad.csv: line " + std::to_string(corrupted) + " is an outlier: its Fz is ";
  CHECK_TEXT(has(out, expect.c_str()), out.c_str());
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
  CHECK_EQUAL(2, beltforce("--csv x.csv --fit nonlinear", out));
  CHECK(has(out, "--fit wants 'joint' or 'linear', got 'nonlinear'"));
  CHECK_EQUAL(2, beltforce("--csv x.csv --force-sigma 0", out));
  CHECK(has(out, "--force-sigma wants a noise level > 0"));
  CHECK_EQUAL(2, beltforce("--csv x.csv --suggest 11", out));
  CHECK_EQUAL(2, beltforce("--csv x.csv --belt-abc 0,1e6,0", out));
  CHECK(has(out, "angles are within +-360 deg"));
}
