// CppUTest runner shared by every test program (host and target).
#include <CppUTest/CommandLineTestRunner.h>

#if defined(BF_TEST_LOCK_MEMORY)
#include <sys/mman.h>

#include <cstdio>
#endif

int main(int argc, char** argv) {
#if defined(BF_TEST_LOCK_MEMORY)
  // The vcan suites run from the 9p work mount of a one-CPU VM: the code of their timeout guards
  // must not need a page fault at the deadline (it would wait for the virtio interrupt thread that
  // a real-time hog keeps from running). Where permitted (root in the VM); a desk run goes on.
  (void)mlockall(MCL_CURRENT);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // -v test names reach the VM console as they start
#endif
  return CommandLineTestRunner::RunAllTests(argc, argv);
}
