// Shared helpers of the vcan suites: the interface under test (BF_VCAN_IF, default vcan0; a
// missing interface fails the test loudly, it is never skipped), a raw injector socket that can
// write anything (error frames included), and a child process with a readable stdout (can-utils,
// beltforced, the beltforce CLI).
//
// No wait without a bound: every Child has a deadline (well below the VM's timeout). A guard
// thread at SCHED_FIFO 98 (where permitted; 99 is the VM step's vm_guard) enforces it even when the child's tree
// hogs the CPU at a real-time priority (on a one-CPU PREEMPT_RT guest nothing below it would run,
// the test's own timeouts included): on expiry it drops the tree to SCHED_OTHER, asks every
// beltforced in it for its statistics (SIGUSR1), then kills the tree. The test then fails with
// what it was waiting for, the child's last output and those statistics (timeout_report()).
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

#include <dirent.h>
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <string>
#include <thread>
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

// fork/exec with stdout+stderr on a pipe, in a process group of its own; killed (SIGTERM, then
// SIGKILL) on destruction; killed by its guard at the deadline.
class Child {
 public:
  static constexpr int kDefaultDeadlineMs = 120000;
  explicit Child(const std::vector<std::string>& argv, int deadline_ms = kDefaultDeadlineMs);
  ~Child();
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  bool started() const { return pid_ > 0; }
  // What the test waits for now: named in the timeout report.
  void waiting_for(const std::string& what) { what_ = what; }
  // Next complete output line, waiting up to timeout_ms; false on timeout or EOF.
  bool read_line(std::string& line, int timeout_ms);
  int wait();  // exit status (or -1); bounded by the deadline
  bool signal(int sig) const { return pid_ > 0 && kill(pid_, sig) == 0; }
  bool timed_out() const { return timed_out_.load(); }
  // "<argv0> did not finish within N s while the test waited for <what>" + last output lines.
  std::string timeout_report();
  // Reads lines until one contains `needle` (kept in `line`); false on timeout/EOF. Every line
  // read is appended to `log` for failure messages.
  bool wait_for(const std::string& needle, int timeout_ms, std::string& line, std::string& log) {
    waiting_for("a line with '" + needle + "'");
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0 || !read_line(line, static_cast<int>(left))) return false;
      log += line + "\n";
      if (line.find(needle) != std::string::npos) return true;
    }
  }

 private:
  void guard(int deadline_ms);
  int pid_ = -1, fd_ = -1;
  std::string buf_, argv0_, what_ = "its exit";
  std::deque<std::string> last_;  // the last output lines read
  int deadline_ms_ = 0;
  std::atomic<bool> exited_{false}, timed_out_{false};
  std::thread guard_;
};

// The processes below `root` (its children, theirs, ...), from /proc.
std::vector<int> descendants(int root);
// Every thread of `pid` to SCHED_OTHER (a real-time hog must not keep the test from running).
void demote(int pid);

// The `key=value` lines of a file (realtime.txt of `beltforce sim cell --realtime`); empty when missing.
std::map<std::string, std::string> read_keyvalues(const std::string& path);

// Runs a shell command (a Child of /bin/sh, bounded by timeout_ms), returns its exit status; 124
// and a message on stderr when it had to be killed.
int run(const std::string& cmd, int timeout_ms = 20000);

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

inline Child::Child(const std::vector<std::string>& argv, int deadline_ms) : argv0_(argv.empty() ? "" : argv[0]), deadline_ms_(deadline_ms) {
  int p[2];
  if (pipe2(p, O_CLOEXEC) < 0) return;
  pid_ = fork();
  if (pid_ == 0) {
    setpgid(0, 0);  // its own group: the guard kills the whole tree
    sched_param sp{};
    sched_setscheduler(0, SCHED_OTHER, &sp);  // the child sets its own priority, never inherits the guard's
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
  if (pid_ > 0) {
    setpgid(pid_, pid_);
    guard_ = std::thread([this, deadline_ms] { guard(deadline_ms); });
  }
}

inline void Child::guard(int deadline_ms) {
  sched_param sp{};
  sp.sched_priority = sched_get_priority_max(SCHED_FIFO) - 1;
  (void)pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);  // not permitted on a desk: fine there
  // clock_nanosleep: a hard hrtimer for a SCHED_FIFO thread, so it fires under any real-time load
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  const long long end_ns = t.tv_sec * 1000000000LL + t.tv_nsec + deadline_ms * 1000000LL;
  for (;;) {
    if (exited_.load()) return;
    clock_gettime(CLOCK_MONOTONIC, &t);
    if (t.tv_sec * 1000000000LL + t.tv_nsec >= end_ns) break;
    const timespec step{0, 20000000};
    clock_nanosleep(CLOCK_MONOTONIC, 0, &step, nullptr);
  }
  std::vector<int> tree = descendants(pid_);
  tree.insert(tree.begin(), pid_);
  for (int p : tree) demote(p);
  for (int p : tree) {
    std::ifstream comm("/proc/" + std::to_string(p) + "/comm");
    std::string name;
    if (std::getline(comm, name) && name == "beltforced") kill(p, SIGUSR1);  // its statistics
  }
  const timespec grace{0, 500000000};
  clock_nanosleep(CLOCK_MONOTONIC, 0, &grace, nullptr);
  timed_out_ = true;
  for (int p : tree) kill(p, SIGKILL);
  kill(-pid_, SIGKILL);
}

inline Child::~Child() {
  if (pid_ > 0) {
    kill(-pid_, SIGTERM);
    kill(pid_, SIGTERM);
    for (int i = 0; i < 100 && waitpid(pid_, nullptr, WNOHANG) == 0; ++i) {
      const timespec t{0, 20000000};
      nanosleep(&t, nullptr);
    }
    kill(-pid_, SIGKILL);
    wait();
  }
  exited_ = true;
  if (guard_.joinable()) guard_.join();
  if (fd_ >= 0) ::close(fd_);
}

inline bool Child::read_line(std::string& line, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const auto nl = buf_.find('\n');
    if (nl != std::string::npos) {
      line = buf_.substr(0, nl);
      buf_.erase(0, nl + 1);
      last_.push_back(line);
      if (last_.size() > 40) last_.pop_front();
      return true;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0 || fd_ < 0) return false;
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
  const int r = waitpid(pid_, &st, 0);  // bounded: the guard kills the child at its deadline
  pid_ = -1;
  exited_ = true;
  return r < 0 ? -1 : (WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st));
}

inline std::string Child::timeout_report() {
  std::string line;
  while (read_line(line, 200)) {
  }  // what the child printed until it was killed (beltforced's statistics among it)
  std::string r = argv0_ + " did not finish within " + std::to_string(deadline_ms_ / 1000) + " s while the test waited for " + what_ +
                  (timed_out() ? " (killed by the test's guard)" : " (not killed: still within its deadline)") + "; last output:\n";
  for (const auto& l : last_) r += "  | " + l + "\n";
  if (!buf_.empty()) r += "  | " + buf_ + "\n";
  return r;
}

inline std::vector<int> descendants(int root) {
  std::vector<std::pair<int, int>> procs;  // (pid, ppid)
  if (DIR* d = opendir("/proc")) {
    while (const dirent* e = readdir(d)) {
      const int pid = std::atoi(e->d_name);
      if (pid <= 0) continue;
      std::ifstream st("/proc/" + std::to_string(pid) + "/stat");
      std::string text;
      std::getline(st, text);
      const auto rp = text.rfind(')');
      if (rp == std::string::npos) continue;
      char state = 0;
      int ppid = 0;
      if (std::sscanf(text.c_str() + rp + 1, " %c %d", &state, &ppid) == 2) procs.emplace_back(pid, ppid);
    }
    closedir(d);
  }
  std::vector<int> out{root};
  for (std::size_t i = 0; i < out.size(); ++i)
    for (const auto& [pid, ppid] : procs)
      if (ppid == out[i]) out.push_back(pid);
  out.erase(out.begin());
  return out;
}

inline void demote(int pid) {
  if (DIR* d = opendir(("/proc/" + std::to_string(pid) + "/task").c_str())) {
    while (const dirent* e = readdir(d)) {
      const int tid = std::atoi(e->d_name);
      sched_param sp{};
      if (tid > 0) sched_setscheduler(tid, SCHED_OTHER, &sp);
    }
    closedir(d);
  }
}

inline std::map<std::string, std::string> read_keyvalues(const std::string& path) {
  std::map<std::string, std::string> kv;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return kv;
}

inline int run(const std::string& cmd, int timeout_ms) {
  Child c({"/bin/sh", "-c", cmd}, timeout_ms);
  c.waiting_for("'" + cmd + "'");
  std::string line, out;
  while (c.read_line(line, timeout_ms)) std::fprintf(stdout, "%s\n", line.c_str());
  const int rc = c.wait();
  if (c.timed_out()) {
    std::fprintf(stderr, "%s", c.timeout_report().c_str());
    return 124;
  }
  return rc;
}

}  // namespace bf::vcan_test
