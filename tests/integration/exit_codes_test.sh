#!/usr/bin/env bash
# Every way a main can fail at start-up ends in exit 2 with a line naming the
# cause, never a signal: bad flags and config (StartupError) and exceptions of
# other kinds (a network file that cannot be read throws std::runtime_error).
# Usage: exit_codes_test.sh BUILD_DIR
set -uo pipefail
build="${1:?usage: $0 BUILD_DIR}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
passed=0
expect_exit2() {  # expect_exit2 NAME NEEDLE CMD...
  local name="$1" needle="$2"
  shift 2
  timeout 60 "$@" > "$tmp/out" 2>&1
  local rc=$?
  if [[ $rc -ne 2 ]]; then
    echo "FAIL: $name exited $rc, not 2:" >&2; cat "$tmp/out" >&2; exit 1
  fi
  if ! grep -q -- "$needle" "$tmp/out"; then
    echo "FAIL: $name: no line naming '$needle':" >&2; cat "$tmp/out" >&2; exit 1
  fi
  passed=$((passed + 1))
}
inproc=(--bus.transport in_process)
echo "not a network file" > "$tmp/junk.nn"
expect_exit2 "learner, unreadable normaliser" "junk.nn" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --normalizer "$tmp/junk.nn"
expect_exit2 "learner, missing normaliser" "/no/such/normalizer.nn" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --normalizer /no/such/normalizer.nn
expect_exit2 "learner, zero-width layer" "hidden" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --hidden 64 0
expect_exit2 "learner, an unknown kernels level" "learner.kernels: 'avx9000' is not one of auto | x86-64" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --learner.kernels avx9000
# The trainers check the learner's settings before they record demonstrations or
# start a process: the distributed one once recorded 100 and ran without the flag.
for mode in "" --distributed; do
  expect_exit2 "train $mode, an unknown kernels level" "learner.kernels: 'sse9' is not one of" \
    "$build/tools/ddpgfd" train $mode --task peg --demos 100 --learner.kernels sse9 --out "$tmp/run-kernels"
  [[ ! -e "$tmp/run-kernels" ]] || { echo "FAIL: train $mode wrote $tmp/run-kernels before refusing" >&2; exit 1; }
done
# Shaped returns have no upper bound at gamma 1: nothing to clip the critic's targets to.
for mode in "" --distributed; do
  expect_exit2 "train $mode, a target clip without a bound" "learner.target_clip: the shaped reward's returns have no upper bound" \
    "$build/tools/ddpgfd" train $mode --task peg --reward shaped --demos 100 --learner.gamma 1 --learner.target_clip true \
    --out "$tmp/run-clip"
  [[ ! -e "$tmp/run-clip" ]] || { echo "FAIL: train $mode wrote $tmp/run-clip before refusing" >&2; exit 1; }
done
expect_exit2 "learner, a target clip without a bound" "learner.target_clip" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --reward shaped --learner.gamma 1 --learner.target_clip true
# A count of resets with no period says nothing about when they happen.
for mode in "" --distributed; do
  expect_exit2 "train $mode, resets without a period" "learner.resets: needs learner.reset_every > 0" \
    "$build/tools/ddpgfd" train $mode --task slot --learner.resets 2 --out "$tmp/run-resets"
  [[ ! -e "$tmp/run-resets" ]] || { echo "FAIL: train $mode wrote $tmp/run-resets before refusing" >&2; exit 1; }
done
# Takeovers need the demonstrator beside the environment: the actor processes have none.
expect_exit2 "train --distributed, takeovers" "--takeover: in one process only" \
  "$build/tools/ddpgfd" train --distributed --task slot --takeover 0.3 --out "$tmp/run-takeover"
[[ ! -e "$tmp/run-takeover" ]] || { echo "FAIL: train --distributed wrote $tmp/run-takeover before refusing" >&2; exit 1; }
expect_exit2 "train, takeovers over 1" "--takeover: must be in" \
  "$build/tools/ddpgfd" train --task slot --takeover 1.5 --out "$tmp/run-takeover"
expect_exit2 "learner, a negative reset period" "learner.reset_every: must be >= 0" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --learner.reset_every -5
expect_exit2 "learner, unknown reward" "sparse | shaped" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --reward dense
expect_exit2 "replay, bad n_step" "n_step" "$build/replay_server/ddpgfd-replay" "${inproc[@]}" --obs_dim 2 --act_dim 2 --n_step 0
expect_exit2 "replay, unknown reward" "sparse | shaped" \
  "$build/replay_server/ddpgfd-replay" "${inproc[@]}" --obs_dim 2 --act_dim 2 --reward dense
expect_exit2 "actor, unknown reward" "sparse | shaped" "$build/actor/ddpgfd-actor" "${inproc[@]}" --reward dense
# A correlation of 1 never forgets its first draw: a constant offset, not noise.
expect_exit2 "actor, noise correlation 1" "noise_correlation: must be in" \
  "$build/actor/ddpgfd-actor" "${inproc[@]}" --task slot --noise_correlation 1
for mode in "" --distributed; do
  expect_exit2 "train $mode, noise correlation -0.5" "noise-correlation: must be in" \
    "$build/tools/ddpgfd" train $mode --task slot --noise-correlation -0.5 --out "$tmp/run-noise"
done
expect_exit2 "train, unknown algo" "ddpgfd | bc" "$build/tools/ddpgfd" train --algo ppo --out "$tmp/run"
expect_exit2 "demos, unknown task" "task" "$build/tools/ddpgfd" demos --task nosuch --count 1 --out "$tmp/d.lcmlog"
# DDS Security: credentials are never overwritten; bad ones fail before any socket opens.
mkdir -p "$tmp/creds" && touch "$tmp/creds/ca.pem"
expect_exit2 "security init, non-empty directory" "exists and is not an empty directory" \
  "$build/tools/ddpgfd" security init "$tmp/creds"
expect_exit2 "replay, unknown DDS role" "'pilot' is not a role" \
  "$build/replay_server/ddpgfd-replay" --obs_dim 2 --act_dim 2 --bus.dds_security "$tmp/creds" --bus.dds_role pilot
expect_exit2 "replay, DDS beyond this host without credentials" "not configured for this host only" \
  "$build/replay_server/ddpgfd-replay" --obs_dim 2 --act_dim 2 --bus.dds_config '<CycloneDDS><Domain Id="any"/></CycloneDDS>'
expect_exit2 "train, missing credentials" "/no/such/credentials is not a directory" \
  "$build/tools/ddpgfd" train --distributed --task slot --dds-security /no/such/credentials --out "$tmp/secure-run"
# Issue 13's outside tester: outputs and periods are checked at start, not at the
# first checkpoint or at shutdown, and no value overflows into a wrong message.
touch "$tmp/a-file"
expect_exit2 "learner, checkpoint_dir is a file" "checkpoint_dir" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --checkpoint_dir "$tmp/a-file"
expect_exit2 "learner, policy_out in no directory" "policy_out" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --policy_out /no/such/dir/p.nn
expect_exit2 "learner, a huge layer" "hidden" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --hidden 100000 100000
expect_exit2 "learner, stats every 1e300 s" "stats_every_s" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --stats_every_s 1e300
mkdir -p "$tmp/ckpt-max"
echo 9223372036854775807 > "$tmp/ckpt-max/versions"
expect_exit2 "learner, versions file at INT64_MAX" "is outside" \
  "$build/learner/ddpgfd-learner" "${inproc[@]}" --obs_dim 2 --act_dim 2 --checkpoint_dir "$tmp/ckpt-max"
expect_exit2 "replay, a zero priority bound" "max_priority" \
  "$build/replay_server/ddpgfd-replay" "${inproc[@]}" --obs_dim 2 --act_dim 2 --max_priority 0
expect_exit2 "replay, per-learner queue over the whole" "max_pending_requests_per_learner" \
  "$build/replay_server/ddpgfd-replay" "${inproc[@]}" --obs_dim 2 --act_dim 2 --max_pending_requests 4 \
  --max_pending_requests_per_learner 5
expect_exit2 "actor, a zero version window" "max_version_jump" \
  "$build/actor/ddpgfd-actor" "${inproc[@]}" --task slot --max_version_jump 0
expect_exit2 "replay, every batch from the demonstrations" "demo_fraction" \
  "$build/replay_server/ddpgfd-replay" "${inproc[@]}" --obs_dim 2 --act_dim 2 --demo_fraction 1
expect_exit2 "train, a demonstration share without demonstrations" "--replay.demo_fraction needs demonstrations" \
  "$build/tools/ddpgfd" train --no-demos --replay.demo_fraction 0.5 --out "$tmp/run"
expect_exit2 "replay, data_dir is a file" "data_dir" \
  "$build/replay_server/ddpgfd-replay" "${inproc[@]}" --obs_dim 2 --act_dim 2 --data_dir "$tmp/a-file"
expect_exit2 "replay, capacity 1e10" "capacity" \
  "$build/replay_server/ddpgfd-replay" "${inproc[@]}" --obs_dim 2 --act_dim 2 --capacity 10000000000
expect_exit2 "replay, capacity past int64" "capacity" \
  "$build/replay_server/ddpgfd-replay" "${inproc[@]}" --obs_dim 2 --act_dim 2 --capacity 99999999999999999999
expect_exit2 "replay, stats every 1e300 s" "stats_every_s" \
  "$build/replay_server/ddpgfd-replay" "${inproc[@]}" --obs_dim 2 --act_dim 2 --stats_every_s 1e300
expect_exit2 "actor, resend after 1e300 s" "resend_after_s" \
  "$build/actor/ddpgfd-actor" "${inproc[@]}" --task slot --resend_after_s 1e300
expect_exit2 "train, out under a file" "a-file" "$build/tools/ddpgfd" train --distributed --out "$tmp/a-file/run" --env-steps 10
# The robot path: the key file and the limits are checked before anything moves.
echo "driver 0000000000000000000000000000000000000000000000000000000000000000" > "$tmp/open.keys"
chmod 644 "$tmp/open.keys"
expect_exit2 "safety, no key file" "safety.key_file" "$build/safety/ddpgfd-safety" "${inproc[@]}"
expect_exit2 "safety, key file readable by others" "readable by others" \
  "$build/safety/ddpgfd-safety" "${inproc[@]}" --safety.key_file "$tmp/open.keys"
"$build/tools/ddpgfd" safety keys --out "$tmp/robot.keys" > /dev/null
expect_exit2 "safety, priority 99" "rt_priority" \
  "$build/safety/ddpgfd-safety" "${inproc[@]}" --safety.key_file "$tmp/robot.keys" --safety.rt_priority 99
expect_exit2 "safety, speed cap above ISO 10218-1" "speed_cap" \
  "$build/safety/ddpgfd-safety" "${inproc[@]}" --safety.key_file "$tmp/robot.keys" --safety.speed_cap 0.5
expect_exit2 "safety, a box of two numbers" "box_min" \
  "$build/safety/ddpgfd-safety" "${inproc[@]}" --safety.key_file "$tmp/robot.keys" --safety.box_min 0 0
expect_exit2 "driver, missing key file" "/no/such.keys" \
  "$build/robot_driver/ddpgfd-driver" "${inproc[@]}" --driver.key_file /no/such.keys
expect_exit2 "driver, vendor backend without an SDK" "vendor" \
  "$build/robot_driver/ddpgfd-driver" "${inproc[@]}" --driver.key_file "$tmp/robot.keys" --driver.backend vendor
expect_exit2 "safety keys, existing file" "robot.keys" "$build/tools/ddpgfd" safety keys --out "$tmp/robot.keys"
# The robot path's start-up errors.
expect_exit2 "robot actor, no key file" "robot.key_file" "$build/actor/ddpgfd-actor" "${inproc[@]}" --env robot --task peg
expect_exit2 "robot actor, a task the arm has not" "peg | drive | clip | cable" \
  "$build/actor/ddpgfd-actor" "${inproc[@]}" --env robot --task slot --robot.key_file "$tmp/robot.keys"
expect_exit2 "robot actor, no gate" "no SAFETY_STATUS" \
  "$build/actor/ddpgfd-actor" "${inproc[@]}" --env robot --task peg --robot.key_file "$tmp/robot.keys" --robot.start_timeout_s 0.5
expect_exit2 "actor, unreadable policy file" "junk.nn" "$build/actor/ddpgfd-actor" "${inproc[@]}" --task peg --policy "$tmp/junk.nn"
expect_exit2 "demos from a missing log" "/no/such.lcmlog" \
  "$build/tools/ddpgfd" demos --from-log /no/such.lcmlog --task peg --out "$tmp/d.lcmlog"
expect_exit2 "demos from a log that is not one" "not an LCM event log" \
  "$build/tools/ddpgfd" demos --from-log "$tmp/junk.nn" --task peg --out "$tmp/d.lcmlog"
expect_exit2 "scene, a zero quaternion" "quaternion" \
  "$build/tools/ddpgfd" scene --socket-pose 0.6 0 0 0 0 0 0 --key-file "$tmp/robot.keys" --lcm-robot-url "udpm://239.255.76.67:7667?ttl=0"
expect_exit2 "train --robot, a task the arm has not" "--robot" "$build/tools/ddpgfd" train --robot --task slot --out "$tmp/run"
# Without CAP_SYS_NICE and CAP_IPC_LOCK (and root's RLIMIT_RTPRIO of 0) SCHED_FIFO
# and mlockall are refused: with safety.require_realtime the gate refuses to
# start; without it, it says so loudly and runs.
norealtime=(setpriv --bounding-set -sys_nice,-ipc_lock --inh-caps -sys_nice,-ipc_lock)
expect_exit2 "safety, real time refused and required" "safety.require_realtime" \
  "${norealtime[@]}" "$build/safety/ddpgfd-safety" "${inproc[@]}" --safety.key_file "$tmp/robot.keys" \
  --safety.require_realtime true
"${norealtime[@]}" "$build/safety/ddpgfd-safety" "${inproc[@]}" --safety.key_file "$tmp/robot.keys" > "$tmp/nort" 2>&1 &
gate=$!
sleep 2
kill -TERM "$gate"; wait "$gate"; rc=$?
if [[ $rc -ne 0 ]] || ! grep -q "NOT REAL-TIME" "$tmp/nort" || ! grep -q "realtime=false" "$tmp/nort"; then
  echo "FAIL: a gate without real time did not run and say so (exit $rc):" >&2; cat "$tmp/nort" >&2; exit 1
fi
passed=$((passed + 1))
echo "$passed passed, 0 failed"
