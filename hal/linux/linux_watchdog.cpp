#include "hal/linux/linux_watchdog.hpp"

#include <fcntl.h>
#include <linux/watchdog.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "hal/linux/monotonic_clock.hpp"

namespace bf::hal {

LinuxWatchdog::LinuxWatchdog(std::string device, std::string marker, bool software)
    : device_(std::move(device)), marker_(std::move(marker)), software_(software) {}

LinuxWatchdog::~LinuxWatchdog() { stop(); }

bool LinuxWatchdog::start(std::uint32_t timeout_ms) {
  if (timeout_ms == 0 || mode_ != Mode::Stopped) return false;
  timeout_ns_ = std::uint64_t{timeout_ms} * 1'000'000u;
  if (!device_.empty()) {
    fd_ = ::open(device_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ >= 0) {
      int secs = static_cast<int>((timeout_ms + 999) / 1000);
      if (ioctl(fd_, WDIOC_SETTIMEOUT, &secs) < 0)
        note_ = device_ + ": WDIOC_SETTIMEOUT refused (" + std::strerror(errno) + "), driver default timeout in use";
      int boot = 0;
      if (ioctl(fd_, WDIOC_GETBOOTSTATUS, &boot) == 0) reset_cause_ = (boot & WDIOF_CARDRESET) != 0;
      ioctl(fd_, WDIOC_KEEPALIVE, 0);
      mode_ = Mode::Device;
      return true;
    }
    note_ = device_ + ": " + std::strerror(errno) + (software_ ? "; using the software watchdog" : "; no watchdog");
  }
  if (!software_) {
    mode_ = Mode::None;
    if (note_.empty()) note_ = "no watchdog (--watchdog none): nothing restarts a stuck daemon";
    return true;
  }
  if (!marker_.empty() && ::access(marker_.c_str(), F_OK) == 0) {
    reset_cause_ = true;
    ::unlink(marker_.c_str());
  }
  last_kick_ns_.store(MonotonicClock{}.now_ns(), std::memory_order_relaxed);
  stop_.store(false);
  mode_ = Mode::Software;
  thread_ = std::thread([this] { monitor(); });
  return true;
}

void LinuxWatchdog::kick() {
  if (mode_ == Mode::Device) ioctl(fd_, WDIOC_KEEPALIVE, 0);
  else last_kick_ns_.store(MonotonicClock{}.now_ns(), std::memory_order_relaxed);
}

void LinuxWatchdog::monitor() {
  const auto period = std::chrono::nanoseconds(timeout_ns_ / 4 ? timeout_ns_ / 4 : 1);
  const MonotonicClock clock;
  while (!stop_.load()) {
    {
      std::unique_lock<std::mutex> lk(m_);
      if (cv_.wait_for(lk, period, [this] { return stop_.load(); })) return;  // stop(): at once
    }
    if (clock.now_ns() - last_kick_ns_.load(std::memory_order_relaxed) <= timeout_ns_) continue;
    if (!marker_.empty()) {
      if (FILE* f = std::fopen(marker_.c_str(), "w")) {
        std::fputs("software watchdog expired\n", f);
        std::fclose(f);
      }
    }
    if (handler_ != nullptr) {
      handler_(handler_ctx_);
      return;
    }
    std::fprintf(stderr, "watchdog: not kicked for %llu ms, exiting\n",
                 static_cast<unsigned long long>(timeout_ns_ / 1'000'000u));
    std::_Exit(kExpiredExit);
  }
}

void LinuxWatchdog::stop() {
  if (mode_ == Mode::Device) {
    if (::write(fd_, "V", 1) != 1) note_ = device_ + ": magic close failed, the board may reset";
    ::close(fd_);
    fd_ = -1;
  } else if (mode_ == Mode::Software) {
    {
      std::lock_guard<std::mutex> lk(m_);
      stop_.store(true);
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  mode_ = Mode::Stopped;
}

}  // namespace bf::hal
