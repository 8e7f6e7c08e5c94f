#include "common/process/child_process.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <stdexcept>
#include <thread>

#include "common/time.h"

namespace ddpgfd {

ChildProcess::ChildProcess(const std::vector<std::string>& argv) : ChildProcess(argv, std::string()) {}

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& output_file) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  int out_fd = -1;
  if (!output_file.empty()) {
    out_fd = open(output_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (out_fd < 0) throw std::runtime_error("cannot open " + output_file);
  }
  // Built before fork: the child of a multi-threaded parent must not
  // allocate (another thread may have held malloc's lock at the fork).
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    // A child must not outlive whoever started it (a killed test, benchmark
    // or launcher): it gets SIGTERM, so it still shuts down cleanly.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (out_fd >= 0) {
      dup2(out_fd, STDOUT_FILENO);
      dup2(out_fd, STDERR_FILENO);
    } else {
      dup2(fds[1], STDOUT_FILENO);
    }
    close(fds[0]);
    close(fds[1]);
    execv(args[0], args.data());
    _exit(127);
  }
  close(fds[1]);
  if (out_fd >= 0) close(out_fd);
  stdout_fd_ = fds[0];
}

ChildProcess::~ChildProcess() {
  if (!exit_status_) {
    kill(pid_, SIGKILL);
    Wait(5000);
  }
  if (stdout_fd_ >= 0) close(stdout_fd_);
}

std::optional<std::string> ChildProcess::ReadLine(int64_t timeout_ms) {
  const int64_t deadline = MonotonicNs() + timeout_ms * 1'000'000;
  while (true) {
    const auto newline = buffer_.find('\n');
    if (newline != std::string::npos) {
      std::string line = buffer_.substr(0, newline);
      buffer_.erase(0, newline + 1);
      return line;
    }
    const int64_t left_ms = (deadline - MonotonicNs()) / 1'000'000;
    if (left_ms <= 0) return std::nullopt;
    pollfd p{stdout_fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left_ms)) <= 0) continue;
    char chunk[4096];
    const ssize_t n = read(stdout_fd_, chunk, sizeof(chunk));
    if (n <= 0) return std::nullopt;  // EOF
    buffer_.append(chunk, static_cast<size_t>(n));
  }
}

std::optional<std::string> ChildProcess::WaitForLine(const std::string& prefix, int64_t timeout_ms) {
  const int64_t deadline = MonotonicNs() + timeout_ms * 1'000'000;
  while (true) {
    const int64_t left_ms = (deadline - MonotonicNs()) / 1'000'000;
    if (left_ms <= 0) return std::nullopt;
    auto line = ReadLine(left_ms);
    if (!line) return std::nullopt;
    if (line->rfind(prefix, 0) == 0) return line;
  }
}

std::optional<int> ChildProcess::Wait(int64_t timeout_ms) {
  if (exit_status_) return exit_status_;
  const int64_t deadline = MonotonicNs() + timeout_ms * 1'000'000;
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return exit_status_;
    }
    if (MonotonicNs() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void ChildProcess::Signal(int signal_number) {
  if (exit_status_) return;  // reaped: the pid may be another process's by now
  kill(pid_, signal_number);
}

}  // namespace ddpgfd
