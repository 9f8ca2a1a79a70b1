#include "hal/virtual/virtual_watchdog.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::hal;

TEST_GROUP(VirtualWatchdog) {
  VirtualClock clock;
};

TEST(VirtualWatchdog, KickedNeverExpires) {
  VirtualWatchdog wd(clock);
  CHECK_FALSE(wd.start(0));
  CHECK(wd.start(10));
  for (int i = 0; i < 100; ++i) {
    clock.advance_us(4000);
    wd.kick();
    CHECK_FALSE(wd.reset_if_expired());
  }
  CHECK_FALSE(wd.caused_last_reset());
}

TEST(VirtualWatchdog, ExpiresAfterTimeoutAndReportsCause) {
  VirtualWatchdog wd(clock);
  wd.start(10);
  clock.advance_us(10'000);
  CHECK_FALSE(wd.expired());  // exactly at the timeout: not yet
  clock.advance_ns(1);
  CHECK(wd.reset_if_expired());
  CHECK(wd.caused_last_reset());
  CHECK_FALSE(wd.running());
  VirtualWatchdog after_reboot(clock, true);
  CHECK(after_reboot.caused_last_reset());
}
