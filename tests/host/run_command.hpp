// Runs a shell command for a black-box test of one of our executables: its output (stdout and,
// unless the test parses stdout alone, stderr together, the order a user sees them) and the exit
// status (-1 when it did not exit normally).
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace bf::testing {

struct CommandResult {
  int status = -1;
  std::string output;
};

inline CommandResult run_command(const std::string& cmd, bool with_stderr = true) {
  CommandResult r;
  FILE* p = popen((with_stderr ? cmd + " 2>&1" : cmd).c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t got;
  while ((got = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, got);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// One of the executables built beside the tests (bin/).
inline CommandResult run_tool(const std::string& tool_and_args) {
  return run_command(std::string(BF_BIN_DIR) + "/" + tool_and_args);
}

}  // namespace bf::testing
