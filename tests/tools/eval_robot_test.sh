#!/usr/bin/env bash
# `ddpgfd eval --robot`: the sim-trained peg policy through the safety gate
# (deploy/config/safety-contact.toml) and the MuJoCo twin in real time, inside
# the caller's network namespace (tests/support/netns_run). The eval's report
# must be what the robot path's own evaluator counted (its log line), and the
# policy that inserts 20 of 20 on the twin (docs/RESULTS.md "Sim to twin")
# must insert at least 1 of 2. A timing fault of this non-RT kernel is cleared
# as an operator would (`ddpgfd safety clear`), as robot_path_test does.
# Usage: eval_robot_test.sh BUILD_DIR SOURCE_DIR
set -uo pipefail
build="${1:?usage: $0 BUILD_DIR SOURCE_DIR}"
source_dir="${2:?usage: $0 BUILD_DIR SOURCE_DIR}"
tmp="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*" >&2
  for f in eval.err eval.out safety.log driver.log; do echo "---- $f" >&2; tail -20 "$tmp/$f" >&2; done
  exit 1
}
"$build/tools/ddpgfd" safety keys --out "$tmp/robot.keys" > /dev/null || fail "safety keys"
"$build/robot_driver/ddpgfd-driver" --driver.key_file "$tmp/robot.keys" --twin.task peg --twin.seed 3 > "$tmp/driver.log" 2>&1 &
pids+=($!)
"$build/safety/ddpgfd-safety" --config "$source_dir/deploy/config/safety-contact.toml" --safety.key_file "$tmp/robot.keys" \
  --safety.actor_ids 1 > "$tmp/safety.log" 2>&1 &
pids+=($!)
( while sleep 2; do "$build/tools/ddpgfd" safety clear --key-file "$tmp/robot.keys" --timeout-s 1 > /dev/null 2>&1; done ) &
pids+=($!)
timeout 150 "$build/tools/ddpgfd" eval --robot --robot.key_file "$tmp/robot.keys" --robot.actor_id 1 \
  --policy "$source_dir/tests/data/peg_sim_policy.nn" --task peg --episodes 2 --json > "$tmp/eval.out" 2> "$tmp/eval.err"
rc=$?
[[ $rc -eq 0 ]] || fail "ddpgfd eval --robot exited $rc"
json="$(tail -1 "$tmp/eval.out")"
# The actor's own count: "stopped after S env steps, E episodes (K successes), A aborted episodes".
line="$(grep -o 'stopped after [0-9]* env steps, [0-9]* episodes ([0-9]* successes), [0-9]* aborted' "$tmp/eval.err" | tail -1)"
[[ -n "$line" ]] || fail "no final line of the robot actor"
read -r steps episodes successes aborted < <(echo "$line" | sed -E 's/[^0-9]+/ /g')
python3 - "$json" "$steps" "$episodes" "$successes" "$aborted" <<'PY' || fail "the report differs from the actor's count"
import json, sys
j = json.loads(sys.argv[1])
steps, episodes, successes, aborted = map(int, sys.argv[2:])
assert j["env"] == "robot", j
assert j["episodes"] == 2 and episodes == 2, (j, episodes)
assert j["successes"] == successes, (j, successes)
assert j["aborted_episodes"] == aborted, (j, aborted)
assert abs(j["mean_steps"] - steps / episodes) < 1e-9, (j, steps, episodes)
assert j["successes"] >= 1, j
assert 0 < j["mean_steps"] <= 30, j
print("eval --robot:", json.dumps(j))
PY
echo "1 passed, 0 failed"
