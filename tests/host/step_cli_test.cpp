// `beltforce step` as a black box: the Fig. 8 table on stdout, and --out creates its folder (a
// fresh checkout has no out/) instead of silently writing nothing.
#include <filesystem>
#include <string>

#include "tests/host/run_command.hpp"
#include "tests/host/scratch_dir.hpp"

#include <CppUTest/TestHarness.h>

TEST_GROUP(StepCli){};

TEST(StepCli, WritesTheTraceIntoANewFolder) {
  bf::testing::ScratchDir scratch{"step_cli"};
  CHECK(scratch.ok());
  const std::string out = scratch / "not/yet/there";
  const auto r = bf::testing::run_tool("beltforce step --out " + out);
  CHECK_EQUAL(0, r.status);
  CHECK(r.output.find("| PID A") != std::string::npos);
  CHECK(std::filesystem::file_size(out + "/step.csv") > 1000);
}
