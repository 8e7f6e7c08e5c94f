#!/usr/bin/env bash
# latest_value_test again under ThreadSanitizer (clang): the mailbox's one
# writer and one reader must show no data race, not just no torn value.
# Usage: latest_value_tsan_test.sh REPO_ROOT
set -euo pipefail
root="${1:?usage: $0 REPO_ROOT}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
clang++ -std=c++20 -O1 -g -fsanitize=thread -I "$root" "$root/tests/common/latest_value_test.cc" \
  -lgtest -lgtest_main -lpthread -o "$tmp/latest_value_tsan"
TSAN_OPTIONS="halt_on_error=1 exitcode=66" "$tmp/latest_value_tsan"
