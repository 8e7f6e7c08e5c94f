#pragma once

// Clang's thread-safety analysis (-Wthread-safety): which mutex guards which
// member, which functions must or must not hold it. Checked by
// scripts/check_thread_safety (a clang pass over every source with
// -Wthread-safety -Werror); other compilers see nothing.
#if defined(__clang__)
#define DDPGFD_TSA(x) __attribute__((x))
#else
#define DDPGFD_TSA(x)
#endif

#define CAPABILITY(x) DDPGFD_TSA(capability(x))
#define SCOPED_CAPABILITY DDPGFD_TSA(scoped_lockable)
#define GUARDED_BY(x) DDPGFD_TSA(guarded_by(x))
#define PT_GUARDED_BY(x) DDPGFD_TSA(pt_guarded_by(x))
#define REQUIRES(...) DDPGFD_TSA(requires_capability(__VA_ARGS__))
#define EXCLUDES(...) DDPGFD_TSA(locks_excluded(__VA_ARGS__))
#define ACQUIRE(...) DDPGFD_TSA(acquire_capability(__VA_ARGS__))
#define RELEASE(...) DDPGFD_TSA(release_capability(__VA_ARGS__))
#define RETURN_CAPABILITY(x) DDPGFD_TSA(lock_returned(x))
#define NO_THREAD_SAFETY_ANALYSIS DDPGFD_TSA(no_thread_safety_analysis)
