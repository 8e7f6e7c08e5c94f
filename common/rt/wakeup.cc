#include "common/rt/wakeup.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include "common/error.h"

namespace ddpgfd::rt {

Wakeup::Wakeup() : fd_(eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  if (fd_ < 0) throw StartupError(std::string("eventfd: ") + std::generic_category().message(errno));
}

Wakeup::~Wakeup() { close(fd_); }

void Wakeup::Notify() {
  const uint64_t one = 1;
  // Non-blocking: the counter cannot overflow in practice, and if it could
  // the waiter is awake anyway.
  [[maybe_unused]] const ssize_t n = write(fd_, &one, sizeof one);
}

bool Wakeup::Wait(int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) <= 0) return false;
  uint64_t count = 0;
  return read(fd_, &count, sizeof count) == static_cast<ssize_t>(sizeof count);
}

}  // namespace ddpgfd::rt
