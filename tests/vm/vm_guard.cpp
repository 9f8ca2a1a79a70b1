// vm_guard SECONDS NAME -- CMD [ARGS...]: runs CMD in the guest and bounds it, even when CMD's
// processes hog the one vCPU at a real-time priority (then ctest's and timeout(1)'s timers, which
// run below them, never fire: on PREEMPT_RT they expire in the SCHED_FIFO 1 softirq thread).
// vm_guard itself runs at the top SCHED_FIFO priority and sleeps on clock_nanosleep, a hard
// hrtimer. At the deadline it prints what ran (the threads with the most CPU time, with their
// scheduling), drops CMD's tree to SCHED_OTHER, asks every beltforced in it for its statistics
// (SIGUSR1), then kills the tree and exits 124. Otherwise it exits with CMD's status.
// Its own pages are locked in memory first: it lives on the 9p work mount, and a page fault at the
// deadline would wait for the virtio interrupt thread that a real-time hog keeps from running.
// For the same reason it demotes the tree before it prints (the serial console drains through an
// interrupt thread too).
#include <dirent.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace {

struct Task {
  int pid = 0, tid = 0, ppid = 0, prio = 0, policy = 0;
  char state = '?';
  unsigned long cpu_ticks = 0;
  std::string comm;
};

std::vector<Task> tasks() {
  std::vector<Task> out;
  DIR* d = opendir("/proc");
  if (!d) return out;
  while (const dirent* e = readdir(d)) {
    const int pid = std::atoi(e->d_name);
    if (pid <= 0) continue;
    const std::string tdir = "/proc/" + std::to_string(pid) + "/task";
    DIR* t = opendir(tdir.c_str());
    if (!t) continue;
    while (const dirent* te = readdir(t)) {
      const int tid = std::atoi(te->d_name);
      if (tid <= 0) continue;
      std::ifstream f(tdir + "/" + te->d_name + "/stat");
      std::string s;
      std::getline(f, s);
      const auto l = s.find('('), r = s.rfind(')');
      if (l == std::string::npos || r == std::string::npos) continue;
      Task k;
      k.pid = pid;
      k.tid = tid;
      k.comm = s.substr(l + 1, r - l - 1);
      unsigned long ut = 0, st = 0;
      long prio = 0;
      unsigned policy = 0;
      // fields after ')': state ppid pgrp session tty tpgid flags minflt cminflt majflt cmajflt utime
      // stime cutime cstime priority nice num_threads itrealvalue starttime vsize rss rsslim ... policy (41)
      std::sscanf(s.c_str() + r + 2, "%c %d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu %*d %*d %ld", &k.state, &k.ppid, &ut, &st, &prio);
      std::string rest = s.substr(r + 2);
      int field = 3;
      std::size_t at = 0;
      while (field < 41 && at != std::string::npos) {
        at = rest.find(' ', at);
        if (at != std::string::npos) ++at;
        ++field;
      }
      if (at != std::string::npos) policy = static_cast<unsigned>(std::strtoul(rest.c_str() + at, nullptr, 10));
      k.cpu_ticks = ut + st;
      k.prio = static_cast<int>(prio);
      k.policy = static_cast<int>(policy);
      out.push_back(k);
    }
    closedir(t);
  }
  closedir(d);
  return out;
}

void nap_ms(long ms) {
  const timespec t{ms / 1000, (ms % 1000) * 1000000};
  clock_nanosleep(CLOCK_MONOTONIC, 0, &t, nullptr);
}

double now_s() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5 || std::string(argv[3]) != "--") {
    std::fprintf(stderr, "usage: vm_guard SECONDS NAME -- CMD [ARGS...]\n");
    return 2;
  }
  const double limit = std::atof(argv[1]);
  const std::string name = argv[2];
  const pid_t child = fork();
  if (child == 0) {
    setpgid(0, 0);
    sched_param sp{};
    sched_setscheduler(0, SCHED_OTHER, &sp);
    execvp(argv[4], argv + 4);
    _exit(127);
  }
  if (child < 0) return 2;
  setpgid(child, child);
  (void)mlockall(MCL_CURRENT | MCL_FUTURE);  // where permitted (root in the VM)
  sched_param sp{};
  sp.sched_priority = sched_get_priority_max(SCHED_FIFO);
  sched_setscheduler(0, SCHED_FIFO, &sp);  // where permitted (root in the VM)
  const double t0 = now_s();
  int st = 0;
  while (now_s() - t0 < limit) {
    if (waitpid(child, &st, WNOHANG) == child) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    nap_ms(50);
  }
  std::vector<Task> all = tasks();  // before the demotion: the scheduling it ran with
  std::sort(all.begin(), all.end(), [](const Task& a, const Task& b) { return a.cpu_ticks > b.cpu_ticks; });
  // the tree below the child
  std::vector<int> tree{child};
  for (std::size_t i = 0; i < tree.size(); ++i)
    for (const Task& k : all)
      if (k.ppid == tree[i] && k.pid == k.tid && std::find(tree.begin(), tree.end(), k.pid) == tree.end()) tree.push_back(k.pid);
  for (const Task& k : all)
    if (std::find(tree.begin(), tree.end(), k.pid) != tree.end()) {
      sched_param other{};
      sched_setscheduler(k.tid, SCHED_OTHER, &other);
    }
  std::printf("\nvm_guard: '%s' did not finish within %.0f s: stopping it. Threads by CPU time (ticks of %ld/s):\n",
              name.c_str(), limit, sysconf(_SC_CLK_TCK));
  for (std::size_t i = 0; i < all.size() && i < 15; ++i)
    std::printf("vm_guard:   %6d/%-6d %-16s state %c %s prio %d cpu %lu\n", all[i].pid, all[i].tid, all[i].comm.c_str(), all[i].state,
                all[i].policy == SCHED_FIFO ? "FIFO" : all[i].policy == SCHED_RR ? "RR" : "other", all[i].prio, all[i].cpu_ticks);
  for (const Task& k : all)
    if (k.pid == k.tid && k.comm == "beltforced" && std::find(tree.begin(), tree.end(), k.pid) != tree.end()) kill(k.pid, SIGUSR1);
  std::fflush(stdout);
  nap_ms(1000);
  for (int p : tree) kill(p, SIGKILL);
  kill(-child, SIGKILL);
  waitpid(child, &st, 0);
  std::printf("vm_guard: '%s' killed after %.0f s\n", name.c_str(), now_s() - t0);
  return 124;
}
