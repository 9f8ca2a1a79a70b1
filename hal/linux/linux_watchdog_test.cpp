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

// Issue 16: --watchdog none still armed a 1 s software watchdog, which ended the daemon on a
// loaded machine. None is none: start() succeeds, nothing runs, nothing can fire.
TEST(LinuxWatchdog, NoneIsNoWatchdogAtAll) {
  std::atomic<bool> fired{false};
  LinuxWatchdog wd("", marker, false);
  wd.on_expiry(flag, &fired);
  CHECK(wd.start(20));
  CHECK(wd.mode() == LinuxWatchdog::Mode::None);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // five timeouts without a kick
  CHECK_FALSE(fired.load());
  CHECK(access(marker.c_str(), F_OK) != 0);
}

// Issue 16: with a 60 s timeout the monitor slept 15 s at a time, and the daemon's exit joined it.
TEST(LinuxWatchdog, StopReturnsAtOnceWhateverTheTimeout) {
  LinuxWatchdog wd("", marker);
  CHECK(wd.start(60000));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));  // the monitor is waiting
  const auto t0 = std::chrono::steady_clock::now();
  wd.stop();
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  CHECK_TEXT(ms < 1000.0, ("stop() took " + std::to_string(ms) + " ms").c_str());  // was up to 15 s
}
