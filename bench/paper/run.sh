#!/usr/bin/env bash
# bench/run paper [--tasks "peg drive clip cable"] [--seeds "1 2 3"] [--jobs J] [--out DIR]
#                 [--methods "ddpgfd_sparse ddpgfd_shaped ddpg_sparse ddpg_shaped bc demo_count"]
#                 [--demo-counts "1 2 3 5 10 100"] [--env-steps K] [--eval-every E] [TRAIN FLAGS]
# The paper's experiment in simulation, each run one `ddpgfd train --task T --seed S` into
# DIR/T/METHOD-seedS/, then bench/paper/aggregate.py (figures, CSVs, the JSON line):
#   ddpgfd_sparse  DDPGfD, sparse reward, 100 demonstrations
#   ddpgfd_shaped  DDPGfD, shaped reward, the same 100 demonstrations
#   ddpg_sparse    DDPG (no demonstrations), sparse reward
#   ddpg_shaped    DDPG (no demonstrations), shaped reward
#   bc             behaviour cloning (L2) of the same 100 demonstrations
#   demo_count     DDPGfD sparse on clip (when clip is in --tasks) with the first N of the
#                  100 demonstrations, N in --demo-counts (DIR/clip/ddpgfd_sparse_demosN-seedS);
#                  N = 100 is clip's ddpgfd_sparse run itself, run once and used twice.
# Demonstrations: DIR/demos/T-100.lcmlog, 100 scripted ones per task (`ddpgfd demos --seed 7`),
# recorded once; DIR/demos/clip-N.lcmlog their first N (bench/paper/demolog.py says why a
# prefix and not `--demos N`); DIR/demos/T-100.json their steps and shaped reward at success.
# Settings: the paper's method, pinned: `--learner.bc_weight 0` (peg's own default adds a
# decaying behaviour-cloning term, which is not the paper's) and 100,000 env steps on every task
# (peg's default run is 40,000); the rest from `--task T`'s defaults (tools/train/task_defaults.cc:
# gamma 0.9, eps_D 1.0, critic layer norm, a curve point every 2,500) and 40 updates per env
# step. --env-steps / --eval-every given here replace those, and any other flag goes to every
# run as given, after the pins (it overrides them, so only for trials).
# Resumable: a run whose summary.json is in DIR is not run again, so a stopped invocation is
# continued by the same command with the same --out, and --tasks / --methods subsets can be run
# one after another into one DIR; the aggregate covers every run in DIR. --jobs runs at a time
# (default: nproc); --out must have no spaces. Long: 75 runs by default (60 + 15 demo-count
# runs), each env steps x 40 updates at ~4,000 updates/s per core: 40,000 env steps are about
# 7 min a run, 100,000 about 17 min, cable's 25 min more (docs/RESULTS.md "The paper's experiment").
set -euo pipefail
build="$1"; shift
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tasks="peg drive clip cable"
methods="ddpgfd_sparse ddpgfd_shaped ddpg_sparse ddpg_shaped bc demo_count"
seeds="1 2 3"
demo_counts="1 2 3 5 10 100"
out="bench/results/paper-$(date -u +%Y%m%dT%H%M%SZ)"
jobs=$(nproc)
given=()  # --eval-every, only when given
env_steps=100000
extra=()
while (($#)); do
  case "$1" in
    --tasks) tasks="$2"; shift 2 ;;
    --methods) methods="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --demo-counts) demo_counts="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --env-steps) env_steps="$2"; shift 2 ;;
    --eval-every) given+=("$1" "$2"); shift 2 ;;
    *) extra+=("$1"); shift ;;
  esac
done
declare -A method_args=(
  [ddpgfd_sparse]="--reward sparse --demos DEMOS"
  [ddpgfd_shaped]="--reward shaped --demos DEMOS"
  [ddpg_sparse]="--reward sparse --no-demos"
  [ddpg_shaped]="--reward shaped --no-demos"
  [bc]="--algo bc --demos DEMOS")
for task in $tasks; do
  case "$task" in
    peg|drive|clip|cable) ;;
    *) echo "paper: unknown task '$task' (peg drive clip cable)" >&2; exit 2 ;;
  esac
done
for method in $methods; do
  [[ -n "${method_args[$method]:-}" || "$method" == demo_count ]] || {
    echo "paper: unknown method '$method' (ddpgfd_sparse ddpgfd_shaped ddpg_sparse ddpg_shaped bc demo_count)" >&2
    exit 2; }
done
counts=""
for n in $demo_counts; do
  if ! [[ "$n" =~ ^[0-9]+$ ]] || ((10#$n < 1 || 10#$n > 100)); then
    echo "paper: --demo-counts: '$n' is not in 1..100" >&2; exit 2
  fi
  counts+=" $((10#$n))"
done
for seed in $seeds; do
  [[ "$seed" =~ ^[0-9]+$ ]] || { echo "paper: --seeds: '$seed' is not a number" >&2; exit 2; }
done
if ! [[ "$jobs" =~ ^[0-9]+$ ]] || ((jobs < 1)); then
  echo "paper: --jobs: '$jobs' is not a positive number" >&2; exit 2
fi
mkdir -p "$out/demos"
ddpgfd="$build/tools/ddpgfd"
[[ -x "$ddpgfd" ]] || { echo "paper: no $ddpgfd (build the ddpgfd target)" >&2; exit 2; }
want_demo_count=0
[[ " $methods " == *" demo_count "* && " $tasks " == *" clip "* && -n "$counts" ]] && want_demo_count=1

# The runs, in this order: task by task, each method's seeds, then the demo-count series.
runs=()
declare -A listed=()
add_run() {  # TASK NAME ARGS
  [[ -n "${listed[$1/$2]:-}" ]] && return 0
  listed[$1/$2]=1
  runs+=("$1/$2|--task $1 $3")
}
for task in $tasks; do
  log="$out/demos/$task-100.lcmlog"
  if [[ ! -f "$log" ]]; then
    echo "paper: recording 100 $task demonstrations (seed 7)" >&2
    "$ddpgfd" demos --task "$task" --count 100 --seed 7 --out "$log" >&2
  fi
  [[ -f "$out/demos/$task-100.json" ]] || {
    python3 "$here/demolog.py" stats "$log" > "$out/demos/$task-100.json.tmp"
    mv "$out/demos/$task-100.json.tmp" "$out/demos/$task-100.json"; }
  for method in $methods; do
    [[ "$method" == demo_count ]] && continue
    for seed in $seeds; do add_run "$task" "$method-seed$seed" "${method_args[$method]/DEMOS/$log} --seed $seed"; done
  done
done
if ((want_demo_count)); then
  for n in $counts; do
    for seed in $seeds; do
      if ((n == 100)); then  # the same run as clip's ddpgfd_sparse: listed once
        add_run clip "ddpgfd_sparse-seed$seed" "--reward sparse --demos $out/demos/clip-100.lcmlog --seed $seed"
        continue
      fi
      log="$out/demos/clip-$n.lcmlog"
      [[ -f "$log" ]] || python3 "$here/demolog.py" prefix "$out/demos/clip-100.lcmlog" "$n" "$log"
      add_run clip "ddpgfd_sparse_demos$n-seed$seed" "--reward sparse --demos $log --seed $seed"
    done
  done
fi

echo "paper: ${#runs[@]} runs into $out, $jobs at a time" >&2
printf '%s\n' "${runs[@]}" | xargs -d '\n' -P "$jobs" -I{} bash -c '
  name="${1%%|*}"; args="${1#*|}"
  if [[ -f "$3/$name/summary.json" ]]; then echo "paper: $name already done" >&2; exit 0; fi
  echo "paper: $name" >&2
  mkdir -p "$3/${name%/*}"
  # $args unquoted: words this script made (paths under --out, which must have no spaces)
  if "$2" train $args --out "$3/$name" --log-level warn "${@:4}" > "$3/$name.log" 2>&1; then
    echo "paper: $name done" >&2
  else
    echo "paper: $name failed (see $3/$name.log)" >&2
  fi
' _ {} "$ddpgfd" "$out" --learner.bc_weight 0 --env-steps "$env_steps" "${given[@]}" "${extra[@]}"
python3 "$here/aggregate.py" "$out"
