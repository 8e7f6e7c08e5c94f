#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace ddpgfd::rt {

// Real-time set-up for the 1 kHz loops (safety gate, robot driver; DESIGN.md
// "Safety", ../shared/facts/realtime.md): SCHED_FIFO is required on this
// kernel (SCHED_OTHER wakes p99 108 ms late under load, FIFO 80 ~0.2 ms),
// memory locked so that no page is faulted in inside the loop.

struct RealtimeReport {
  bool memory_locked = false;
  bool fifo = false;
  int priority = 0;      // the SCHED_FIFO priority obtained (0: none)
  std::string problem;   // what was refused and why ("" when nothing was)
  bool realtime() const { return memory_locked && fifo; }
};

// Locks every present and future page of the process (mlockall), keeps
// freed memory in the process (glibc: no trimming, no mmap'd chunks, so a
// free/malloc pair outside the loop cannot unmap a page the loop touches),
// gives threads started afterwards `thread_stack_bytes` of stack (not
// glibc's 8 MB: all of it would be locked), and touches `stack_bytes` of the
// calling thread's stack. Call once, early, after reading secret files and
// before any thread starts.
RealtimeReport LockMemory(size_t stack_bytes = 256 * 1024, size_t thread_stack_bytes = 1024 * 1024);

// Puts the calling thread under SCHED_FIFO at `priority` (1..98: 99
// outranks the kernel's own threads; refused here). Threads created by it
// afterwards inherit the policy (glibc's default PTHREAD_INHERIT_SCHED), which
// is how the transports' I/O threads get theirs.
RealtimeReport MakeThisThreadFifo(int priority);

// Touches `bytes` of the calling thread's stack so those pages are present
// before the loop starts.
void PrefaultStack(size_t bytes);

// Minor page faults of the calling thread so far (getrusage RUSAGE_THREAD).
int64_t ThreadMinorFaults();

// Heap allocations by the calling thread so far, when the process runs with
// the allocation counter preloaded (LD_PRELOAD=libddpgfd_malloc_counter.so:
// glibc 2.36 has no malloc hooks, so counting needs interposition); -1 when
// it does not. Call ResolveAllocationCounter() once before the loop (it
// looks the counter up with dlsym, which may allocate).
void ResolveAllocationCounter();
int64_t ThreadAllocations();

}  // namespace ddpgfd::rt
