// `beltforce sim sweep` as a black box: one row per seed and controller in sweep.csv, the
// per-controller table in sweep.md, and usage errors refused with exit code 2.
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/host/run_command.hpp"
#include "tests/host/scratch_dir.hpp"

#include <CppUTest/TestHarness.h>

namespace {
bool has(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST_GROUP(SimSweepCli) {
  bf::testing::ScratchDir scratch{"sweep_cli"};
  std::string dir = scratch.path();
  void setup() override { CHECK(scratch.ok()); }
};

TEST(SimSweepCli, TwoSeedsTwoControllers) {
  const auto r = bf::testing::run_tool("beltforce sim sweep --seeds 2 --first-seed 5 --controllers dual,traditional --out " + dir);
  CHECK_EQUAL(0, r.status);
  CHECK(has(r.output, "2 seeds (5..6)"));
  CHECK(has(r.output, "| dual fuzzy PID + speed gain |"));
  CHECK(has(r.output, "| traditional PID + speed gain |"));
  std::ifstream csv(dir + "/sweep.csv");
  std::string line;
  int rows = 0, seed5 = 0;
  std::getline(csv, line);
  CHECK(has(line, "removal_error_pct"));
  while (std::getline(csv, line)) {
    ++rows;
    if (line.rfind("5,", 0) == 0) ++seed5;
    CHECK(has(line, ",1,0"));  // completed, no fault
  }
  CHECK_EQUAL(4, rows);
  CHECK_EQUAL(2, seed5);
  std::ifstream md(dir + "/sweep.md");
  std::stringstream text;
  text << md.rdbuf();
  CHECK(has(text.str(), "seeds removal <= 3 %"));
}

TEST(SimSweepCli, UsageErrors) {
  CHECK_EQUAL(2, bf::testing::run_tool("beltforce sim sweep --seeds 0").status);
  CHECK_EQUAL(2, bf::testing::run_tool("beltforce sim sweep --bogus 1").status);
  CHECK_EQUAL(2, bf::testing::run_tool("beltforce sim sweep --seeds").status);
  const auto r = bf::testing::run_tool("beltforce sim sweep --scenario /nonexistent.scn");
  CHECK_EQUAL(2, r.status);
  CHECK(has(r.output, "nonexistent.scn"));
}
