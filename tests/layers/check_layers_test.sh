#!/usr/bin/env bash
# Tests scripts/check_layers on small fake trees (never on the real one).
# Usage: tests/layers/check_layers_test.sh [REPO_ROOT]
# REPO_ROOT defaults to two levels above this script. Each case builds a fresh
# tree; the first failing case stops the test with a message naming it.
set -euo pipefail

ROOT="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
CHECK="$ROOT/scripts/check_layers"
[[ -x "$CHECK" ]] || { echo "check_layers_test: $CHECK is not executable" >&2; exit 1; }

WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT

passed=0
tree_count=0
CASE=""

fail() {
  echo "FAIL [$CASE]: $*" >&2
  echo "--- exit status: $rc" >&2
  echo "--- stdout:" >&2; cat "$WORK/out" >&2
  echo "--- stderr:" >&2; cat "$WORK/err" >&2
  echo "$passed passed, 1 failed" >&2
  exit 1
}

# put FILE LINE...: writes the lines into FILE of the current tree.
put() {
  local file="$TREE/$1"; shift
  mkdir -p "$(dirname "$file")"
  printf '%s\n' "$@" > "$file"
}

# new_tree: a fresh tree whose includes are all allowed.
new_tree() {
  tree_count=$((tree_count + 1))
  TREE="$WORK/tree$tree_count"
  mkdir -p "$TREE"
  put common/x.h '#pragma once' '#include <lcm/lcm_coretypes.h>' '#include "lcmtypes/ddpgfd_msgs/t.hpp"'
  put nn/a.h '#pragma once' '#include "common/x.h"' '#include <Eigen/Dense>' '#include <vector>'
  put core/t.h '#pragma once' '#include "nn/a.h"'
  put msgs/m.h '#pragma once' '#include "core/t.h"' '#include "lcmtypes/ddpgfd_msgs/t.hpp"'
  put learner/ok.cc '#include "learner/ok.h"' '#include "msgs/m.h"' '#include <spdlog/spdlog.h>'
  put learner/ok.h '#pragma once' '#include "ddpgfd_msgs/x.hpp"'
  put tools/main.cc '#include "learner/ok.h"' '#include <CLI/CLI.hpp>'
  put tests/nn/a_test.cc '#include "nn/a.h"' '#include "tools/main.h"' '#include <gtest/gtest.h>'
}

# run_check ARGS...: runs the checker; sets rc, leaves stdout/stderr in files.
run_check() {
  rc=0
  "$CHECK" "$@" > "$WORK/out" 2> "$WORK/err" || rc=$?
}

expect_rc() { [[ "$rc" == "$1" ]] || fail "expected exit $1, got $rc"; }
expect_out() { grep -qF -- "$1" "$WORK/out" || fail "stdout lacks '$1'"; }
expect_err() { grep -qF -- "$1" "$WORK/err" || fail "stderr lacks '$1'"; }
expect_no_err() { ! grep -qF -- "$1" "$WORK/err" || fail "stderr has '$1'"; }
expect_err_lines() {
  local n; n="$(grep -c ' may not include ' "$WORK/err" || true)"
  [[ "$n" == "$1" ]] || fail "expected $1 violation line(s), got $n"
}
pass() { passed=$((passed + 1)); echo "ok - $CASE"; }

CASE="clean tree passes"
new_tree
run_check --root "$TREE"
expect_rc 0; expect_out "check_layers: OK (8 files,"; expect_err_lines 0
pass

CASE="replay_server may not include actor"
new_tree
put replay_server/bad.cc '#include <vector>' '' '#include "actor/nstep.h"'
run_check --root "$TREE"
expect_rc 1; expect_err 'replay_server/bad.cc:3: replay_server may not include "actor/nstep.h"'
expect_err "check_layers: 1 forbidden include(s)"; expect_err_lines 1
pass

CASE="'#  include' with spaces is read"
new_tree
put replay_server/spaced.cc '#include <vector>' '  #  include   "actor/nstep.h"'
run_check --root "$TREE"
expect_rc 1; expect_err 'replay_server/spaced.cc:2:'; expect_err 'actor/nstep.h'
pass

CASE="pure core file may not include MuJoCo"
new_tree
put core/pure.h '#pragma once' '#include <mujoco/mujoco.h>'
run_check --root "$TREE"
expect_rc 1; expect_err 'core/pure.h:2: core/pure.h may not include "mujoco/mujoco.h" (pure: no LCM, DDS or MuJoCo)'
expect_err_lines 1
pass

CASE="pure nn file may not include the bus"
new_tree
put nn/bus_user.cc '#include "common/bus/bus.h"'
run_check --root "$TREE"
expect_rc 1; expect_err 'nn/bus_user.cc:1:'; expect_err 'pure: no LCM, DDS or MuJoCo'
pass

CASE="non-pure replay_server file may use LCM"
new_tree
put replay_server/service.cc '#include <lcm/lcm_coretypes.h>' '#include "common/bus/bus.h"'
put replay_server/sum_tree.h '#pragma once' '#include "common/x.h"'
run_check --root "$TREE"
expect_rc 0; expect_out "check_layers: OK"
pass

CASE="ddpgfd_update may not include the config registry"
new_tree
put learner/ddpgfd_update.h '#pragma once' '#include "nn/a.h"' '#include "common/config/config_registry.h"'
run_check --root "$TREE"
expect_rc 1; expect_err 'learner/ddpgfd_update.h:3: learner/ddpgfd_update.h may not include "common/config/config_registry.h"'
expect_err 'config registry or CLI11'; expect_err_lines 1
pass

CASE="other learner files may include the config registry"
new_tree
put learner/learner_service.h '#pragma once' '#include "common/config/config_registry.h"' '#include <CLI/CLI.hpp>'
run_check --root "$TREE"
expect_rc 0
pass

CASE="commented-out includes are ignored"
new_tree
put nn/x.h '#pragma once' '// #include "actor/a.h"' '/* #include "actor/b.h"' '#include "actor/c.h" */' \
  'const char* p = "logs/*.bin";' '#include "common/x.h"  // not "actor/d.h"'
run_check --root "$TREE"
expect_rc 0; expect_out "check_layers: OK"; expect_no_err "actor/"
pass

CASE="an include after a string holding /* is still read"
new_tree
put nn/y.cc 'const char* p = "logs/*.bin";' '#include "actor/a.h"'
run_check --root "$TREE"
expect_rc 1; expect_err 'nn/y.cc:2: nn may not include "actor/a.h"'
pass

CASE="an include after a line comment holding /* is still read"
new_tree
put nn/z.cc '// reads logs/*.bin' '#include "actor/a.h"'
run_check --root "$TREE"
expect_rc 1; expect_err 'nn/z.cc:2: nn may not include "actor/a.h"'
pass

CASE="a library file may not include tools"
new_tree
put actor/main.cc '#include "msgs/m.h"' '#include "tools/signal_wait.h"'
run_check --root "$TREE"
expect_rc 1; expect_err 'actor/main.cc:2: actor may not include "tools/signal_wait.h"'
pass

CASE="lcmtypes may include no project folder"
new_tree
put lcmtypes/checks.h '#include "common/x.h"'
run_check --root "$TREE"
expect_rc 1; expect_err 'lcmtypes/checks.h:1: lcmtypes may not include "common/x.h"'
pass

CASE="bench may not include tests"
new_tree
put bench/b.cc '#include "tools/main.h"' '#include "tests/support/util.h"'
run_check --root "$TREE"
expect_rc 1; expect_err 'bench/b.cc:2: bench may not include "tests/support/util.h"'
expect_err_lines 1
pass

CASE="every violation is counted"
new_tree
put replay_server/bad.cc '#include "actor/nstep.h"' '#include "learner/ok.h"'
put sim/env.hpp '#include "actor/a.h"'
run_check --root "$TREE"
expect_rc 1; expect_err "check_layers: 3 forbidden include(s)"; expect_err_lines 3
pass

CASE="build folders and folders outside the table are not checked"
new_tree
put nn/build-native/gen.h '#include "actor/a.h"'
put build/nn/gen.h '#include "actor/a.h"'
put nn/.git/x.h '#include "actor/a.h"'
put scripts/tool.cc '#include "actor/a.h"'
put docs/example.cpp '#include <mujoco/mujoco.h>'
put nn/notes.txt '#include "actor/a.h"'
run_check --root "$TREE"
expect_rc 0; expect_out "check_layers: OK (8 files,"
pass

CASE="--root that is not a directory exits 2"
run_check --root /nonexistent
expect_rc 2; expect_err "/nonexistent"
pass

CASE="--print-table lists the layers"
run_check --print-table
expect_rc 0; expect_out "lcmtypes"; expect_out "replay_server -> msgs, core, nn, common, lcmtypes"
expect_out "pure: no LCM, DDS or MuJoCo"
pass

echo "$passed passed, 0 failed"
