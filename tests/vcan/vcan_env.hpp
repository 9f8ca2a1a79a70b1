// Shared helpers of the vcan suites: the interface under test (BF_VCAN_IF, default vcan0; a
// missing interface fails the test loudly, it is never skipped), a raw injector socket that can
// write anything (error frames included), and a child process with a readable stdout (can-utils).
#pragma once

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <CppUTest/TestHarness.h>

namespace bf::vcan_test {

// The interface name; fails the current test when it does not exist.
std::string interface_or_fail();

// A bare CAN_RAW socket bound to the interface, for frames the port under test must not craft itself.
class RawInjector {
 public:
  explicit RawInjector(const std::string& ifname);
  ~RawInjector();
  bool ok() const { return fd_ >= 0; }
  bool write(const can_frame& f);

 private:
  int fd_ = -1;
};

// fork/exec with stdout+stderr on a pipe; killed (SIGTERM) on destruction.
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv);
  ~Child();
  bool started() const { return pid_ > 0; }
  // Next complete output line, waiting up to timeout_ms; false on timeout or EOF.
  bool read_line(std::string& line, int timeout_ms);
  int wait();  // exit status (or -1)
  bool signal(int sig) const { return pid_ > 0 && kill(pid_, sig) == 0; }
  // Reads lines until one contains `needle` (kept in `line`); false on timeout/EOF. Every line
  // read is appended to `log` for failure messages.
  bool wait_for(const std::string& needle, int timeout_ms, std::string& line, std::string& log) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0 || !read_line(line, static_cast<int>(left))) return false;
      log += line + "\n";
      if (line.find(needle) != std::string::npos) return true;
    }
  }

 private:
  int pid_ = -1, fd_ = -1;
  std::string buf_;
};

// Runs a shell command, returns its exit status.
int run(const std::string& cmd);

// ---- implementation (header-only: the vcan_tests target globs *_test.cpp only) ----


inline std::string interface_or_fail() {
  const char* env = std::getenv("BF_VCAN_IF");
  std::string name = env && *env ? env : "vcan0";
  if (if_nametoindex(name.c_str()) == 0)
    FAIL(("no SocketCAN interface '" + name + "': run these suites inside tests/vm/vcan-run.sh or create it "
          "(ip link add dev " + name + " type vcan && ip link set up " + name + ")").c_str());
  return name;
}

inline RawInjector::RawInjector(const std::string& ifname) {
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) return;
  const can_filter none{0, 0};
  setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, &none, 0);  // this socket only writes
  sockaddr_can a{};
  a.can_family = AF_CAN;
  a.can_ifindex = static_cast<int>(if_nametoindex(ifname.c_str()));
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0) {
    ::close(fd_);
    fd_ = -1;
  }
}
inline RawInjector::~RawInjector() {
  if (fd_ >= 0) ::close(fd_);
}
inline bool RawInjector::write(const can_frame& f) { return ::write(fd_, &f, sizeof f) == static_cast<ssize_t>(sizeof f); }

inline Child::Child(const std::vector<std::string>& argv) {
  int p[2];
  if (pipe2(p, O_CLOEXEC) < 0) return;
  pid_ = fork();
  if (pid_ == 0) {
    dup2(p[1], 1);
    dup2(p[1], 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    _exit(127);
  }
  ::close(p[1]);
  fd_ = p[0];
}

inline Child::~Child() {
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    wait();
  }
  if (fd_ >= 0) ::close(fd_);
}

inline bool Child::read_line(std::string& line, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const auto nl = buf_.find('\n');
    if (nl != std::string::npos) {
      line = buf_.substr(0, nl);
      buf_.erase(0, nl + 1);
      return true;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return false;
    pollfd pf{fd_, POLLIN, 0};
    if (poll(&pf, 1, static_cast<int>(left)) <= 0) return false;
    char tmp[512];
    const ssize_t n = ::read(fd_, tmp, sizeof tmp);
    if (n <= 0) return false;
    buf_.append(tmp, static_cast<std::size_t>(n));
  }
}

inline int Child::wait() {
  if (pid_ <= 0) return -1;
  int st = 0;
  const int r = waitpid(pid_, &st, 0);
  pid_ = -1;
  return r < 0 ? -1 : (WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st));
}

inline int run(const std::string& cmd) {
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

}  // namespace bf::vcan_test
