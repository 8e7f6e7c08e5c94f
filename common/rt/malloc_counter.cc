// libddpgfd_malloc_counter.so: counts heap allocations per thread, for the
// "no allocation in the loop" checks (glibc 2.36 has no malloc hooks; like
// Drake's LimitMalloc, the allocation functions are interposed). Preload it
// (LD_PRELOAD) into a process; common/rt/realtime.h's ThreadAllocations()
// finds ddpgfd_thread_allocations() through dlsym and reads the calling
// thread's count. Every call is forwarded to glibc's own implementation.
#include <cstddef>
#include <cstdint>

// The interposed functions must carry glibc's names (reserved, lower case).
// NOLINTBEGIN(bugprone-reserved-identifier, readability-identifier-naming)
extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t n, size_t size);
void* __libc_realloc(void* p, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
void __libc_free(void* p);

// initial-exec TLS: no allocation and no lock on first use in a thread.
static __thread int64_t t_allocations __attribute__((tls_model("initial-exec"))) = 0;

__attribute__((visibility("default"))) int64_t ddpgfd_thread_allocations() { return t_allocations; }

__attribute__((visibility("default"))) void* malloc(size_t size) {
  ++t_allocations;
  return __libc_malloc(size);
}
__attribute__((visibility("default"))) void* calloc(size_t n, size_t size) {
  ++t_allocations;
  return __libc_calloc(n, size);
}
__attribute__((visibility("default"))) void* realloc(void* p, size_t size) {
  ++t_allocations;
  return __libc_realloc(p, size);
}
__attribute__((visibility("default"))) void* memalign(size_t alignment, size_t size) {
  ++t_allocations;
  return __libc_memalign(alignment, size);
}
__attribute__((visibility("default"))) void* aligned_alloc(size_t alignment, size_t size) {
  ++t_allocations;
  return __libc_memalign(alignment, size);
}
__attribute__((visibility("default"))) int posix_memalign(void** out, size_t alignment, size_t size) {
  ++t_allocations;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
__attribute__((visibility("default"))) void free(void* p) { __libc_free(p); }
}
// NOLINTEND(bugprone-reserved-identifier, readability-identifier-naming)
