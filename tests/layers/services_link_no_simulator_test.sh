#!/usr/bin/env bash
# ddpgfd-replay and ddpgfd-learner link no MuJoCo (the learner learns its
# sizes from the replay server and its normaliser from a file), while the
# actor, which runs the simulator, does: so the check itself can fail.
# Usage: services_link_no_simulator_test.sh BUILD_DIR
set -euo pipefail
build="${1:?usage: $0 BUILD_DIR}"
passed=0
# ldd's whole output first: grep -q closing the pipe early would fail it under pipefail.
links_mujoco() {
  local libs
  libs="$(ldd "$1")"
  [[ "$libs" == *libmujoco* ]]
}
for bin in replay_server/ddpgfd-replay learner/ddpgfd-learner; do
  if links_mujoco "$build/$bin"; then
    echo "FAIL: $bin links MuJoCo:" >&2
    ldd "$build/$bin" | grep mujoco >&2
    exit 1
  fi
  passed=$((passed + 1))
done
if ! links_mujoco "$build/actor/ddpgfd-actor"; then
  echo "FAIL: ddpgfd-actor shows no MuJoCo in ldd: the check cannot see a simulator" >&2
  exit 1
fi
passed=$((passed + 1))
echo "$passed passed, 0 failed"
