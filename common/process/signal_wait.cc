#include "common/process/signal_wait.h"

#include <pthread.h>

#include <csignal>
#include <atomic>
#include <ctime>
#include <thread>

namespace ddpgfd {

namespace {

sigset_t TerminationSet() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}

}  // namespace

void BlockTerminationSignals() {
  const sigset_t set = TerminationSet();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

void WaitForTerminationSignal() {
  const sigset_t set = TerminationSet();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  int signal_number = 0;
  sigwait(&set, &signal_number);
}

bool TerminationSignalWithin(int64_t timeout_ms) {
  const sigset_t set = TerminationSet();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  timespec timeout{static_cast<time_t>(timeout_ms / 1000), static_cast<long>((timeout_ms % 1000) * 1'000'000)};
  return sigtimedwait(&set, nullptr, &timeout) > 0;
}

void RunUntilTerminationSignal(const std::function<void()>& run, const std::function<void()>& stop) {
  std::atomic<bool> done{false};
  std::thread watcher([&] {
    while (!done && !TerminationSignalWithin(200)) {
    }
    stop();
  });
  // An exception out of run() still ends the watcher first: a joinable
  // std::thread destroyed while it propagates would abort the process.
  try {
    run();
  } catch (...) {
    done = true;
    watcher.join();
    throw;
  }
  done = true;
  watcher.join();
}

}  // namespace ddpgfd
