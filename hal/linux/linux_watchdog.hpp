// bf::hal::Watchdog on Linux. start() uses the kernel watchdog device (/dev/watchdog) when it can
// be opened: WDIOC_SETTIMEOUT (whole seconds, rounded up), kick = WDIOC_KEEPALIVE, stop = magic
// close ('V'), caused_last_reset = WDIOC_GETBOOTSTATUS & WDIOF_CARDRESET. Otherwise (no device,
// no permission: a desk machine) it falls back to a software watchdog: a monitor thread that,
// when not kicked within the timeout, writes the marker file (so the next start reports
// caused_last_reset) and ends the process with exit code kExpiredExit, for systemd to restart.
// kick() is one relaxed atomic store (software) or one ioctl (device): fit for the control loop.
// With no device and software = false there is no watchdog at all (start() succeeds, Mode::None):
// desk and test runs that must not be ended by a slow machine. stop() returns at once (the monitor
// waits on a condition variable, not in a sleep of a quarter of the timeout).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "hal/watchdog.hpp"

namespace bf::hal {

class LinuxWatchdog {
 public:
  enum class Mode : std::uint8_t { Stopped, Device, Software, None };
  static constexpr int kExpiredExit = 75;

  // device: "" to never try a device. marker: file recording a software-watchdog expiry ("" = none).
  // software: the fallback when there is no device (false: none at all).
  explicit LinuxWatchdog(std::string device = "/dev/watchdog", std::string marker = "", bool software = true);
  ~LinuxWatchdog();
  LinuxWatchdog(const LinuxWatchdog&) = delete;
  LinuxWatchdog& operator=(const LinuxWatchdog&) = delete;

  bool start(std::uint32_t timeout_ms);
  void kick();
  bool caused_last_reset() const { return reset_cause_; }
  void stop();  // orderly shutdown: disarms (device: magic close)

  Mode mode() const { return mode_; }
  const std::string& note() const { return note_; }  // why the device was not used, etc.

  // Test hook (software mode): called instead of exiting when the watchdog expires.
  using ExpiryHandler = void (*)(void* ctx);
  void on_expiry(ExpiryHandler h, void* ctx) { handler_ = h; handler_ctx_ = ctx; }

 private:
  void monitor();

  std::string device_, marker_, note_;
  bool software_ = true;
  Mode mode_ = Mode::Stopped;
  int fd_ = -1;
  bool reset_cause_ = false;
  std::uint64_t timeout_ns_ = 0;
  std::atomic<std::uint64_t> last_kick_ns_{0};
  std::atomic<bool> stop_{false};
  std::mutex m_;
  std::condition_variable cv_;
  std::thread thread_;
  ExpiryHandler handler_ = nullptr;
  void* handler_ctx_ = nullptr;
};
static_assert(Watchdog<LinuxWatchdog>);

}  // namespace bf::hal
