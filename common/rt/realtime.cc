#include "common/rt/realtime.h"

#include <dlfcn.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

namespace ddpgfd::rt {

RealtimeReport LockMemory(size_t stack_bytes, size_t thread_stack_bytes) {
  RealtimeReport r;
  // Threads started from now on get small stacks: every page of each is
  // locked and present, and a killed process's exit frees them in the kernel
  // (not preemptible here) while the other real-time process waits -- 8 MB
  // glibc stacks made that a measurable stall of the driver's loop.
  pthread_attr_t attributes;
  if (pthread_attr_init(&attributes) == 0) {
    if (pthread_attr_setstacksize(&attributes, thread_stack_bytes) == 0) pthread_setattr_default_np(&attributes);
    pthread_attr_destroy(&attributes);
  }
  // Freed memory stays in the heap, and no allocation gets its own mapping:
  // otherwise another thread's free could return a page and its next malloc
  // fault one in (mlockall locks mappings, it cannot keep them).
  // Once at start-up, before the loop's threads exist.
  mallopt(M_TRIM_THRESHOLD, -1);  // NOLINT(concurrency-mt-unsafe)
  mallopt(M_MMAP_MAX, 0);         // NOLINT(concurrency-mt-unsafe)
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.memory_locked = true;
  } else {
    r.problem = std::string("mlockall refused: ") + std::generic_category().message(errno) +
                " (needs CAP_IPC_LOCK or a high enough RLIMIT_MEMLOCK, e.g. LimitMEMLOCK=infinity)";
  }
  PrefaultStack(stack_bytes);
  return r;
}

RealtimeReport MakeThisThreadFifo(int priority) {
  RealtimeReport r;
  if (priority < 1 || priority > 98) {
    r.problem = "SCHED_FIFO priority " + std::to_string(priority) +
                " refused: use 1..98 (99 outranks the kernel's own threads)";
    return r;
  }
  sched_param param{};
  param.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (rc == 0) {
    r.fifo = true;
    r.priority = priority;
  } else {
    r.problem = std::string("SCHED_FIFO ") + std::to_string(priority) + " refused: " + std::generic_category().message(rc) +
                " (needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least that, e.g. LimitRTPRIO=" +
                std::to_string(priority) + ")";
  }
  return r;
}

void PrefaultStack(size_t bytes) {
  // Stack memory below this frame, touched page by page through a volatile
  // pointer (the compiler may not drop the writes).
  auto* p = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (size_t i = 0; i < bytes; i += 4096) p[i] = 0;
}

int64_t ThreadMinorFaults() {
  rusage usage{};
  if (getrusage(RUSAGE_THREAD, &usage) != 0) return -1;
  return usage.ru_minflt;
}

namespace {
using CounterFn = int64_t (*)();
std::atomic<CounterFn> g_counter{nullptr};
}  // namespace

void ResolveAllocationCounter() {
  auto* fn = reinterpret_cast<CounterFn>(dlsym(RTLD_DEFAULT, "ddpgfd_thread_allocations"));
  g_counter.store(fn, std::memory_order_release);
}

int64_t ThreadAllocations() {
  const CounterFn fn = g_counter.load(std::memory_order_acquire);
  return fn != nullptr ? fn() : -1;
}

}  // namespace ddpgfd::rt
