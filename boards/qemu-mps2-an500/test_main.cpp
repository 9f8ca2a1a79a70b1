// On-target test runner: every portable CppUTest suite (firmware/**/*_test.cpp) plus the
// shared golden vectors (tests/target/*_test.cpp), run under qemu-system-arm -M mps2-an500.
// The return value becomes QEMU's exit status (semihosting SYS_EXIT_EXTENDED).
// Arguments come from the semihosting command line: QEMU's -append "..." is passed to CppUTest,
// e.g. -append "-g ParamTable" runs one group. Without -append: "-v" (every test named, so a
// hang or a fault is attributable).
#include <cstddef>

#include "boards/cortex-m/semihost.hpp"

#include <CppUTest/CommandLineTestRunner.h>

namespace {
char g_cmdline[512];
const char* g_argv[32];
}  // namespace

int main() {
  int argc = 0;
  g_argv[argc++] = "target_tests";
  if (bf::semihost::cmdline(g_cmdline, sizeof g_cmdline) > 0) {
    // First word is the image name; the rest are CppUTest arguments, split at spaces.
    char* p = g_cmdline;
    bool first = true;
    while (*p != '\0' && argc < 31) {
      while (*p == ' ') *p++ = '\0';
      if (*p == '\0') break;
      if (!first) g_argv[argc++] = p;
      first = false;
      while (*p != '\0' && *p != ' ') ++p;
    }
  }
  if (argc == 1) g_argv[argc++] = "-v";
  return CommandLineTestRunner::RunAllTests(argc, g_argv);
}
