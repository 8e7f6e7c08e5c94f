#!/usr/bin/env bash
# bench/run scaling [--out DIR] [--replay-sizes "..."] [--widths "..."] [--batches "..."] [--actors "..."]
# The scaling curves of docs/BENCHMARKS.md "Scaling", one after another (no build may run meanwhile):
#   replay   sum tree and replay: sample (batch 256) and priority-update cost against the number
#            of items, 1e4 .. 1e7, exponential priorities, random keys (bench_replay --scaling)
#   learner  DDPGfD updates/s on one thread against width 32 .. 512 and batch 32 .. 1024
#            (bench_learner --grid)
#   stack    replay ingest and sampled items/s against slot actors 1, 4, 16, 64, a learner,
#            no rate limit (bench_stack --actors, in a network namespace)
# Each JSON goes to DIR (default bench/results/scaling-TIMESTAMP); bench/scaling/plot.py draws
# DIR/scaling.png and prints the summary JSON line (the last line of stdout).
set -euo pipefail
build="$1"; shift
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
out="bench/results/scaling-$(date -u +%Y%m%dT%H%M%SZ)"
replay_sizes="10000 30000 100000 300000 1000000 3000000 10000000"
widths="32 64 128 256 512"
batches="32 64 128 256 512 1024"
actors="1 4 16 64"
while (($#)); do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --replay-sizes) replay_sizes="$2"; shift 2 ;;
    --widths) widths="$2"; shift 2 ;;
    --batches) batches="$2"; shift 2 ;;
    --actors) actors="$2"; shift 2 ;;
    *) echo "scaling: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
# shellcheck disable=SC2086 # the lists are words on purpose
{
  echo "scaling: replay against items ($replay_sizes)" >&2
  "$build/bench/bench_replay" --scaling $replay_sizes | tail -n 1 > "$out/replay.json"
  echo "scaling: learner against width ($widths) and batch ($batches)" >&2
  "$build/bench/bench_learner" --grid $widths --grid-batches $batches --min-time 0.5 | tail -n 1 > "$out/learner.json"
  echo "scaling: stack ingest against actors ($actors)" >&2
  tests/support/netns_run "$build/bench/bench_stack" --bin "$build" --ingest-only --actors $actors | tail -n 1 > "$out/stack.json"
}
python3 "$here/plot.py" "$out"
