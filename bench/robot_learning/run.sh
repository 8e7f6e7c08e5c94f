#!/usr/bin/env bash
# bench/robot_learning/run.sh BUILD_DIR [--minutes M] [--demos N] [--seed S] [--out DIR] [TRAIN FLAGS]
# Learning on the twin in real time (bench/run robot-learning): N demonstrations
# recorded on the MuJoCo twin through the safety gate (`ddpgfd demos --robot`),
# then `ddpgfd train --robot` -- driver (twin), gate, replay server, learner and
# one robot actor, no sim actors -- at 40 updates per env step (the rate
# limiter), for M minutes of robot (wall) time. Every 5th robot episode acts
# without noise: the success of the last 10 of those against robot minutes is
# the curve (robot_curve.csv). A gate fault is cleared after 2 s by the
# launcher (--auto-clear, as an operator would) and counted. Run inside a
# network namespace (bench/run does); needs root for SCHED_FIFO; nothing else
# (no build) may run meanwhile: a stalled real-time loop faults the gate.
# Last line of stdout: JSON with robot_minutes_to_90 (null if never),
# final_success, gate_faults and the run's figures. Any other argument goes to
# `ddpgfd train --robot` after the script's own flags (so it wins), e.g.
# --learner.bc_weight 0 for the paper's DDPGfD instead of peg's default.
set -euo pipefail
build="$1"; shift
minutes=60; demos=100; seed=1; out=""; extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --minutes) minutes="$2"; shift 2 ;;
    --demos) demos="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    *) extra+=("$1"); shift ;;
  esac
done
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$(cd "$build" && pwd)"
[[ -n "$out" ]] || out="$repo/runs/robot-learning-$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$out/demo-logs"
ddpgfd="$build/tools/ddpgfd"
keys="$out/robot.keys"
[[ -f "$keys" ]] || "$ddpgfd" safety keys --out "$keys" >&2

# 1. Demonstrations on the twin: driver + gate, the scripted demonstrator as
#    a teleoperator through the gate (actor id 1, the gate's default allow-list).
if [[ ! -f "$out/demos.lcmlog" ]]; then
  "$build/robot_driver/ddpgfd-driver" --driver.key_file "$keys" --twin.task peg --twin.seed "$seed" \
    > "$out/demo-logs/driver.log" 2>&1 & driver=$!
  "$build/safety/ddpgfd-safety" --config "$repo/deploy/config/safety-contact.toml" --safety.key_file "$keys" \
    > "$out/demo-logs/safety.log" 2>&1 & gate=$!
  # As an operator would: a gate fault is cleared (the recorder then goes on); counted.
  ( while sleep 3; do "$ddpgfd" safety clear --key-file "$keys" --timeout-s 2 >> "$out/demo-logs/clears.log" 2>&1; done ) &
  clearer=$!
  trap 'kill $driver $gate $clearer 2>/dev/null || true' EXIT
  sleep 2
  start=$(date +%s)
  "$ddpgfd" demos --robot --key-file "$keys" --actor-id 1 --task peg --count "$demos" --seed "$seed" \
    --out "$out/demos.lcmlog" > "$out/demo-logs/demos.log" 2>&1
  echo "robot_learning: $demos demonstrations recorded on the twin in $(( $(date +%s) - start )) s," \
       "$(grep -c '^cleared' "$out/demo-logs/clears.log" || true) gate fault(s) cleared" >&2
  kill $clearer; kill $gate; sleep 0.5; kill $driver; wait $gate $driver 2>/dev/null || true
  trap - EXIT
fi

# 2. Learning on the twin in real time.
"$ddpgfd" train --robot --task peg --reward sparse --demos "$out/demos.lcmlog" --key-file "$keys" --seed "$seed" \
  --updates-per-step 40 --robot-minutes "$minutes" --env-steps 100000000 --auto-clear --no-evaluator \
  --final-eval-episodes 50 --out "$out/train" "${extra[@]}" > "$out/train.log" 2>&1

python3 - "$out" "$demos" "$minutes" <<'PY'
import json, sys
out, demos, minutes = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
s = json.load(open(f"{out}/train/summary.json"))
r = s["robot"]
print(f"robot-learning: {r['episodes']} robot episodes, {r['env_steps']} steps in {r['minutes']:.1f} min; "
      f"noise-free success (last 10) {r['final_success']}; 90% at {r['robot_minutes_to_90']} min; "
      f"{r['gate_faults']} gate faults", file=sys.stderr)
updates = s.get("updates", 0)
import os, re
clears = 0
if os.path.exists(f"{out}/demo-logs/clears.log"):
    clears = sum(1 for line in open(f"{out}/demo-logs/clears.log") if line.startswith("cleared"))
print(json.dumps({"benchmark": "robot-learning", "demos": demos, "minutes_budget": minutes,
                  "demo_gate_faults": clears,
                  "robot_minutes": r["minutes"], "robot_env_steps": r["env_steps"], "robot_episodes": r["episodes"],
                  "updates": updates, "updates_per_robot_step": updates / max(1, r["env_steps"]),
                  "robot_minutes_to_90": r["robot_minutes_to_90"], "final_success": r["final_success"],
                  "gate_faults": r["gate_faults"], "auto_clears": r["auto_clears"],
                  "sim_final_success": s.get("final_eval_success"), "out": out}))
PY
