// A child process (beltforced in the real-time cell) with its stdout and stderr in a log file:
// started with posix_spawn, signalled, waited for with a timeout, killed if it outlives us.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace bf::cellsim {

class ChildProcess {
 public:
  // Throws std::runtime_error when the program cannot be started.
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_path);
  ~ChildProcess();  // SIGKILL + reap if still running
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool signal(int sig) const;
  // Exit code (128 + signal when killed by one); -1 while still running after timeout_ms.
  int wait(int timeout_ms);
  bool running();
  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_; }
  std::string log() const;  // the log file's text so far
  // Waits until the log contains `needle`; false on timeout or when the process exited.
  bool wait_for_log(const std::string& needle, int timeout_ms);

 private:
  pid_t pid_ = -1;
  int status_ = -1;
  std::string log_;
};

}  // namespace bf::cellsim
