#pragma once

#include <cstdint>

namespace ddpgfd::rt {

// Wakes one waiting thread from the real-time loop (an eventfd): Notify()
// is one non-blocking write system call, no lock and no allocation, so the
// loop can hand its output to an I/O thread that publishes it. Wakes
// coalesce: a waiter that was slow sees one wake-up for several notifies
// (it then reads the newest value from a LatestValue mailbox).
class Wakeup {
 public:
  Wakeup();  // throws StartupError when no eventfd can be made
  ~Wakeup();
  Wakeup(const Wakeup&) = delete;
  Wakeup& operator=(const Wakeup&) = delete;

  void Notify();
  // Blocks until notified or `timeout_ms` passes; true when notified.
  bool Wait(int timeout_ms);

 private:
  int fd_ = -1;
};

}  // namespace ddpgfd::rt
