#include "tools/signal_wait.h"

#include <pthread.h>

#include <csignal>

namespace ddpgfd {

void WaitForTerminationSignal() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  int signal_number = 0;
  sigwait(&set, &signal_number);
}

}  // namespace ddpgfd
