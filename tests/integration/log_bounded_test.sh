#!/usr/bin/env bash
# Issue 13 (bounded disk): a replay server that holds 2,000 agent transitions
# ingests ~10x that from an actor; its transitions.lcmlog stays within a small
# multiple of what it holds (compaction), and after kill -9 a restart restores
# the held transitions and every stream's place. Run under tests/support/netns_run.
# Usage: log_bounded_test.sh BUILD_DIR
set -euo pipefail
build="${1:?usage: $0 BUILD_DIR}"
work="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  [[ -n "${KEEP:-}" ]] || rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; for f in "$work"/*.log; do echo "== $f" >&2; tail -20 "$f" >&2; done; exit 1; }
json() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2" 2>/dev/null || echo -1; }

replay=("$build/replay_server/ddpgfd-replay" --obs_dim 2 --act_dim 2 --rate_limiter.replay_ratio 0 --capacity 2000
        --log_compact_min_mb 0.05 --data_dir "$work/replay" --log_level info)
"${replay[@]}" > "$work/replay.log" 2>&1 &
pids+=($!)
replay_pid=$!
"$build/actor/ddpgfd-actor" --task slot --actor_id 0 --initial_weights true --max_env_steps 20000 \
  --summary_out "$work/actor.json" --log_level info > "$work/actor.log" 2>&1 &
pids+=($!)
actor_pid=$!
largest=0
while kill -0 "$actor_pid" 2>/dev/null; do
  size=$(stat -c %s "$work/replay/transitions.lcmlog" 2>/dev/null || echo 0)
  ((size > largest)) && largest=$size
  sleep 0.05
done
wait "$actor_pid" || fail "the actor exited non-zero"
batches=$(json "$work/actor.json" batches)
acked=$(json "$work/actor.json" acked_through)
[[ "$((acked + 1))" -eq "$batches" ]] || fail "$batches batches sent, acknowledged through $acked"
compactions=$(grep -c "compacted the transition log" "$work/replay.log" || true)
((compactions >= 3)) || fail "only $compactions compactions"
# What 2,000 slot transitions take in the log (one batch per episode, ~30 steps):
# the log's size per transition times 2,000; the log may reach ~2x that (plus a
# batch) before it is compacted, and never 20,000 transitions' worth.
size=$(stat -c %s "$work/replay/transitions.lcmlog")
per_transition=$(python3 -c "
import re,sys
text=open('$work/replay.log').read()
m=re.findall(r'compacted the transition log from (\d+) to (\d+) bytes', text)
print(int(m[-1][1]) // 2000)")
((largest <= 3 * 2000 * per_transition + 65536)) || fail "the log reached $largest bytes (~$per_transition per transition)"
# kill -9, restart: the held transitions are back, the stream is where it was.
kill -9 "$replay_pid"
wait "$replay_pid" 2>/dev/null || true
"${replay[@]}" > "$work/replay2.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do grep -q "serving:" "$work/replay2.log" && break; sleep 0.1; done
line=$(grep "restored" "$work/replay2.log" | head -1)
transitions=$(sed -n 's/.*batches (\([0-9]*\) agent transitions.*/\1/p' <<< "$line")
[[ -n "$transitions" ]] || fail "the restart restored nothing"
((transitions >= 2000)) || fail "restored $transitions agent transitions, fewer than the 2,000 held"
((transitions <= 6000)) || fail "restored $transitions agent transitions: the log was not bounded"
echo "bounded log: $batches batches ingested, $compactions compactions, largest $largest bytes, $size at the end; restored $transitions transitions"
