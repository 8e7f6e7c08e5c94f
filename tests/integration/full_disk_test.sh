#!/usr/bin/env bash
# Issue 13: disk full under the replay server's --data_dir, then space freed,
# then kill -9 and a restart: every batch the actor saw acknowledged is
# restored, none is acknowledged while the log cannot take it, and the server
# keeps running meanwhile. The data directory is a 1 MiB tmpfs in a private
# mount namespace (this script makes one); the buses are the network
# namespace's (run under tests/support/netns_run).
# Usage: full_disk_test.sh BUILD_DIR
set -euo pipefail
build="${1:?usage: $0 BUILD_DIR}"
if [[ "${DDPGFD_IN_MOUNTNS:-}" != 1 ]]; then
  if ! unshare --mount --propagation private true 2>/dev/null; then
    echo "full_disk_test: cannot create a mount namespace (needs root)" >&2
    exit 1
  fi
  exec unshare --mount --propagation private env DDPGFD_IN_MOUNTNS=1 "$0" "$@"
fi
work="$(mktemp -d)"
disk="$work/disk"
mkdir -p "$disk"
mount -t tmpfs -o size=1m tmpfs "$disk"
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  umount "$disk" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; for f in "$work"/*.log; do echo "== $f" >&2; tail -20 "$f" >&2; done; exit 1; }
json() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2" 2>/dev/null || echo -1; }

# All but ~64 kB of the disk taken by a filler file.
dd if=/dev/zero of="$disk/filler" bs=1k count=960 status=none 2>/dev/null || true
replay=("$build/replay_server/ddpgfd-replay" --obs_dim 2 --act_dim 2 --rate_limiter.replay_ratio 0
        --data_dir "$disk/replay" --stats_every_s 0.5 --log_level info)
"${replay[@]}" > "$work/replay.log" 2>&1 &
pids+=($!)
replay_pid=$!
"$build/actor/ddpgfd-actor" --task slot --actor_id 0 --initial_weights true --max_env_steps 3000 \
  --resend_after_s 0.5 --summary_out "$work/actor.json" --stats_every_s 0.2 --log_level info > "$work/actor.log" 2>&1 &
pids+=($!)
actor_pid=$!

# The disk fills: the server says so and keeps running; acks stop moving.
for _ in $(seq 200); do grep -q "is not acknowledged" "$work/replay.log" && break; sleep 0.1; done
grep -q "is not acknowledged" "$work/replay.log" || fail "the disk never filled"
kill -0 "$replay_pid" || fail "the replay server died on a full disk"
sleep 1
acked_full=$(json "$work/actor.json" acked_through)
sleep 2
[[ "$(json "$work/actor.json" acked_through)" == "$acked_full" ]] || fail "acknowledged while the disk was full"
[[ "$acked_full" -ge 0 ]] || fail "nothing was acknowledged before the disk filled"

# Space returns: the actor's resends are logged and acknowledged; it finishes its steps.
rm "$disk/filler"
for _ in $(seq 300); do kill -0 "$actor_pid" 2>/dev/null || break; sleep 0.1; done
kill -0 "$actor_pid" 2>/dev/null && fail "the actor did not finish after space returned"
wait "$actor_pid" || fail "the actor exited non-zero"
acked=$(json "$work/actor.json" acked_through)
batches=$(json "$work/actor.json" batches)
[[ "$acked" -gt "$acked_full" ]] || fail "nothing acknowledged after space returned ($acked)"
[[ "$((acked + 1))" -eq "$batches" ]] || fail "$batches batches sent, acknowledged through $acked"

# kill -9 and a restart on the same data directory: every acknowledged batch is back.
kill -9 "$replay_pid"
wait "$replay_pid" 2>/dev/null || true
"${replay[@]}" > "$work/replay2.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do grep -q "serving:" "$work/replay2.log" && break; sleep 0.1; done
restored=$(sed -n 's/.*restored \([0-9]*\) batches.*/\1/p' "$work/replay2.log" | head -1)
[[ -n "$restored" ]] || fail "the restart restored nothing"
[[ "$restored" -eq "$batches" ]] || fail "restored $restored batches of $batches acknowledged"
grep -q "damaged" "$work/replay2.log" && fail "the log had a damaged region after the full disk"
echo "full disk: acknowledged through $acked_full while full, $batches batches acknowledged, $restored restored after kill -9"
