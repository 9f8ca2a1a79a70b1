#include "hal/linux/linux_watchdog.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include <CppUTest/TestHarness.h>

using namespace bf::hal;

namespace {
void flag(void* ctx) { static_cast<std::atomic<bool>*>(ctx)->store(true); }
}  // namespace

TEST_GROUP(LinuxWatchdog) {
  std::string marker = "/tmp/bf_wd_marker_" + std::to_string(getpid());
  void teardown() override { std::remove(marker.c_str()); }
};

TEST(LinuxWatchdog, MissingDeviceFallsBackToSoftware) {
  LinuxWatchdog wd("/nonexistent/watchdog", marker);
  CHECK(wd.start(1000));
  CHECK(wd.mode() == LinuxWatchdog::Mode::Software);
  CHECK(wd.note().find("/nonexistent/watchdog") != std::string::npos);
  CHECK_FALSE(wd.caused_last_reset());
  CHECK_FALSE(wd.start(1000));  // already running
  wd.stop();
  CHECK(wd.mode() == LinuxWatchdog::Mode::Stopped);
}

TEST(LinuxWatchdog, KickedSoftwareWatchdogDoesNotFire) {
  std::atomic<bool> fired{false};
  LinuxWatchdog wd("", marker);
  wd.on_expiry(flag, &fired);
  wd.start(50);
  for (int i = 0; i < 20; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    wd.kick();
  }
  wd.stop();
  CHECK_FALSE(fired.load());
}

TEST(LinuxWatchdog, StarvedSoftwareWatchdogFiresAndLeavesMarker) {
  std::atomic<bool> fired{false};
  {
    LinuxWatchdog wd("", marker);
    wd.on_expiry(flag, &fired);
    wd.start(20);
    for (int i = 0; i < 200 && !fired.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    CHECK(fired.load());
  }
  LinuxWatchdog next("", marker);
  next.start(1000);
  CHECK(next.caused_last_reset());
  CHECK(access(marker.c_str(), F_OK) != 0);  // consumed
}

TEST(LinuxWatchdog, ZeroTimeoutRefused) {
  LinuxWatchdog wd("", "");
  CHECK_FALSE(wd.start(0));
}
