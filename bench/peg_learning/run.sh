#!/usr/bin/env bash
# bench/run peg-learning [--env-steps K] [--seeds "1 2 3"] [--out DIR] [--jobs J]
#                         [--methods "ddpgfd_sparse bc ddpg_sparse ddpg_shaped"]
# DDPGfD sparse with 100 demonstrations vs DDPG sparse without vs DDPG shaped
# vs BC on the same demonstrations, each seed a separate `ddpgfd train` run;
# then bench/peg_learning/aggregate.py: curves.csv, summary.csv, curves.png,
# and the JSON line. Long: started by hand, documented in docs/RESULTS.md.
# --methods runs a subset; runs already in DIR are kept and aggregated too, so
# the methods can be run one after another into the same --out DIR. A run
# whose summary.json is already in DIR is not run again (resume after a stop).
set -euo pipefail
build="$1"; shift
env_steps=100000
seeds="1 2 3"
out="bench/results/peg-learning-$(date -u +%Y%m%dT%H%M%SZ)"
jobs=$(nproc)
methods="ddpgfd_sparse bc ddpg_sparse ddpg_shaped"
extra=()
while (($#)); do
  case "$1" in
    --env-steps) env_steps="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --methods) methods="$2"; shift 2 ;;
    *) extra+=("$1"); shift ;;
  esac
done
mkdir -p "$out"
ddpgfd="$build/tools/ddpgfd"
demos="$out/peg-demos-100.lcmlog"
[[ -f "$demos" ]] || "$ddpgfd" demos --task peg --count 100 --seed 7 --out "$demos" >&2
# No tuning flags: `--task peg` brings the settings measured to learn it
# (tools/train/task_defaults.cc: gamma 0.9, eps_D 1.0, layer norm in the
# critic) and 40 updates per env step; extra flags override them.
common=(--task peg --env-steps "$env_steps" --log-level warn --eval-every 5000 "${extra[@]}")
declare -A method_args=(
  [ddpgfd_sparse]="--reward sparse --demos $demos"
  [bc]="--algo bc --demos $demos"
  [ddpg_sparse]="--reward sparse --no-demos"
  [ddpg_shaped]="--reward shaped --no-demos")
runs=()  # in the order given: by default DDPGfD first, the baselines after
for method in $methods; do
  [[ -n "${method_args[$method]:-}" ]] || { echo "peg-learning: unknown method '$method'" >&2; exit 2; }
  for seed in $seeds; do runs+=("$method-seed$seed|${method_args[$method]} --seed $seed"); done
done
printf '%s\n' "${runs[@]}" | xargs -P "$jobs" -I{} bash -c '
  name="${1%%|*}"; args="${1#*|}"
  if [[ -f "$3/$name/summary.json" ]]; then echo "peg-learning: $name already done" >&2; exit 0; fi
  echo "peg-learning: $name" >&2
  "$2" train $args --out "$3/$name" "${@:4}" > "$3/$name.log" 2>&1 || echo "peg-learning: $name failed (see $3/$name.log)" >&2
' _ {} "$ddpgfd" "$out" "${common[@]}"
/usr/bin/python3 bench/peg_learning/aggregate.py "$out"
