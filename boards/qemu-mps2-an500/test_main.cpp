// On-target test runner: every portable CppUTest suite (firmware/**/*_test.cpp) plus the
// shared golden vectors (tests/target/*_test.cpp), run under qemu-system-arm -M mps2-an500.
// The return value becomes QEMU's exit status (semihosting SYS_EXIT_EXTENDED).
#include <CppUTest/CommandLineTestRunner.h>

int main() {
  // No command line on bare metal; "-v" names every test so a hang or fault is attributable.
  const char* argv[] = {"target_tests", "-v"};
  return CommandLineTestRunner::RunAllTests(2, argv);
}
