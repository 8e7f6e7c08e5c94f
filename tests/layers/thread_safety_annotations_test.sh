#!/usr/bin/env bash
# common/mutex.h is annotated so that clang's analysis sees the locks: a
# guarded member read under MutexLock compiles, the same read without it, or
# after Unlock(), is an error. (So scripts/check_thread_safety's "0 findings"
# means something.)  Usage: thread_safety_annotations_test.sh REPO_ROOT
set -euo pipefail
root="${1:?usage: $0 REPO_ROOT}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
check() {  # check NAME EXPECT(ok|error) BODY
  local name="$1" expect="$2" body="$3"
  cat > "$tmp/$name.cc" <<CC
#include "common/mutex.h"
struct Counter {
  ddpgfd::Mutex mutex;
  int value GUARDED_BY(mutex) = 0;
  int Run();
};
int Counter::Run() {
  $body
}
CC
  local rc=0
  clang++ -std=c++20 -fsyntax-only -Wthread-safety -Werror -I "$root" "$tmp/$name.cc" > "$tmp/$name.out" 2>&1 || rc=$?
  if [[ "$expect" == ok && $rc -ne 0 ]]; then
    echo "FAIL: $name should compile:" >&2; cat "$tmp/$name.out" >&2; exit 1
  fi
  if [[ "$expect" == error ]] && { [[ $rc -eq 0 ]] || ! grep -q "requires holding mutex" "$tmp/$name.out"; }; then
    echo "FAIL: $name should be a thread-safety error:" >&2; cat "$tmp/$name.out" >&2; exit 1
  fi
  passed=$((passed + 1))
}
passed=0
check locked ok 'ddpgfd::MutexLock lock(mutex); return ++value;'
check unlocked error 'return ++value;'
check after_unlock error 'ddpgfd::MutexLock lock(mutex); lock.Unlock(); return value;'
check relocked ok 'ddpgfd::MutexLock lock(mutex); lock.Unlock(); lock.Lock(); return value;'
echo "$passed passed, 0 failed"
