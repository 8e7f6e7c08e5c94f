#pragma once

#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ddpgfd {

// A child process (multi-process tests, benchmarks, launchers): started with
// argv, its stdout read line by line, killed (SIGKILL) if still running when
// this object goes.
class ChildProcess {
 public:
  explicit ChildProcess(const std::vector<std::string>& argv);  // throws std::runtime_error
  // Its stdout and stderr appended to `output_file` instead (ReadLine sees EOF).
  // Either way the child gets SIGTERM if the thread that started it dies.
  ChildProcess(const std::vector<std::string>& argv, const std::string& output_file);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Next line of stdout (without '\n'), or nullopt on EOF or timeout.
  std::optional<std::string> ReadLine(int64_t timeout_ms);
  // Reads lines until one starts with `prefix`; returns it, or nullopt.
  std::optional<std::string> WaitForLine(const std::string& prefix, int64_t timeout_ms);
  // Exit status (WEXITSTATUS, or 128 + signal), or nullopt on timeout.
  std::optional<int> Wait(int64_t timeout_ms);
  void Signal(int signal_number);
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string buffer_;
  std::optional<int> exit_status_;
};

}  // namespace ddpgfd
