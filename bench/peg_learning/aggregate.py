#!/usr/bin/python3
"""Aggregates the runs of bench/run peg-learning (DIR/METHOD-seedS/{curve.csv,
summary.json}) into DIR/curves.csv (mean and per-seed success rate and shaped
reward against env steps per method), DIR/summary.csv, DIR/curves.png (gnuplot)
and prints one JSON line: each method's final success mean over seeds, steps
per successful insertion against the demonstrations', wall time."""
import csv
import glob
import json
import os
import subprocess
import sys

METHODS = ["ddpgfd_sparse", "ddpg_sparse", "ddpg_shaped", "bc"]


def main(out):
    result = {"benchmark": "peg-learning"}
    rows = []
    curves = {}
    for method in METHODS:
        runs = sorted(d for d in glob.glob(os.path.join(out, method + "-seed*")) if os.path.isdir(d))
        summaries, per_seed = [], []
        for run in runs:
            try:
                with open(os.path.join(run, "summary.json")) as f:
                    summaries.append(json.load(f))
                with open(os.path.join(run, "curve.csv")) as f:
                    per_seed.append(list(csv.DictReader(f)))
            except FileNotFoundError:
                print(f"peg-learning: {run} is incomplete", file=sys.stderr)
        if not summaries:
            result[method] = None
            continue
        n = len(summaries)
        result[method] = sum(s["final_eval_success"] for s in summaries) / n
        result[method + "_seeds"] = n
        steps = [s["steps_per_success"] for s in summaries if s["final_eval_success"] > 0]
        result[method + "_steps_per_success"] = sum(steps) / len(steps) if steps else None  # seeds that succeeded
        result[method + "_wall_s"] = sum(s["wall_s"] for s in summaries) / n
        if method == "ddpgfd_sparse":
            result["demo_mean_steps"] = summaries[0]["demo_mean_steps"]
        for s, run in zip(summaries, runs):
            rows.append([method, os.path.basename(run), s["final_eval_success"], s["steps_per_success"],
                         s["env_steps"], s["wall_s"]])
        length = min(len(c) for c in per_seed)
        curves[method] = [
            (int(per_seed[0][i]["env_step"]),
             sum(float(c[i]["success_rate"]) for c in per_seed) / len(per_seed),
             sum(float(c[i]["mean_shaped"]) for c in per_seed) / len(per_seed))
            for i in range(length)]
    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "run", "final_success", "steps_per_success", "env_steps", "wall_s"])
        w.writerows(rows)
    with open(os.path.join(out, "curves.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "env_step", "success_rate_mean", "shaped_mean"])
        for method, points in curves.items():
            for p in points:
                w.writerow([method, *p])
    script = [f"set terminal pngcairo size 1000,550", f"set output '{out}/curves.png'",
              "set datafile separator ','", "set key bottom right noenhanced", "set grid",
              "set xlabel 'environment steps'", "set ylabel 'success rate (mean of seeds)'", "set yrange [0:1.05]",
              "set title 'peg insertion: DDPGfD vs DDPG vs BC'"]
    plots = []
    for method in curves:
        data = os.path.join(out, f"curve_{method}.dat")
        with open(data, "w") as f:
            for p in curves[method]:
                f.write(f"{p[0]},{p[1]},{p[2]}\n")
        plots.append(f"'{data}' using 1:2 with linespoints lw 2 title '{method} success'")
        plots.append(f"'{data}' using 1:3 with lines dt 2 title '{method} shaped'")
    if plots:
        script.append("plot " + ", ".join(plots))
        subprocess.run(["gnuplot"], input="\n".join(script), text=True, check=False)
    print(json.dumps(result))


if __name__ == "__main__":
    main(sys.argv[1])
