#!/usr/bin/env python3
"""bench/scaling/plot.py DIR: the scaling figure and summary from DIR/{replay,learner,stack}.json.

Writes DIR/scaling.png (three panels: replay cost against items with the caches marked where the
sum tree outgrows them and a log2(n) guide through the first point; learner GFLOP/s against the
batch, a line per width; replay ingest against the number of actors) and prints one JSON line:
  replay: per size the four costs; log_ratio = cost at the largest / at the smallest size against
          log2(largest) / log2(smallest) (1: exactly logarithmic; above: the caches' share)
  learner: the grid, the best peak_fraction and where
  stack: ingest transitions/s and sampled items/s per actor count, per variant
A missing input file leaves its part out.
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from gnuplot import Figures, gp_quote  # noqa: E402


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def replay_part(replay):
    rows = replay["rows"]
    keys = ["tree_sample_ns_per_item", "tree_update_ns", "replay_sample_ns_per_item", "replay_priority_update_ns"]
    first, last = rows[0], rows[-1]
    logs = math.log2(last["items"]) / math.log2(first["items"])
    return {
        "items": [r["items"] for r in rows],
        **{k: [r[k] for r in rows] for k in keys},
        "log_ratio": {k: (last[k] / first[k]) / logs for k in keys},
        "caches_bytes": replay.get("caches_bytes", {}),
    }


def replay_plot(fig, replay):
    rows = replay["rows"]
    n0, first = rows[0]["items"], rows[0]["tree_sample_ns_per_item"]
    data = fig.data("replay.dat", [[r["items"], r["tree_sample_ns_per_item"], r["tree_update_ns"],
                                    r["replay_sample_ns_per_item"], r["replay_priority_update_ns"],
                                    first * math.log2(r["items"]) / math.log2(n0)] for r in rows])
    lines = ["set logscale x 10", "set logscale y 2", "set xlabel 'items in the replay'",
             "set ylabel 'ns (per sampled item, per update)'", "set key top left",
             "set title 'replay: cost against items (exponential priorities, random keys)'"]
    # Where the sum tree (2 x next power of two x 8 bytes) fills each cache.
    for name, size in sorted(replay.get("caches_bytes", {}).items(), key=lambda kv: kv[1]):
        n_fit = size / 16.0
        if rows[0]["items"] <= n_fit <= rows[-1]["items"]:
            lines.append(f"set arrow from {n_fit}, graph 0 to {n_fit}, graph 1 nohead dt 3 lc rgb 'gray40'")
            lines.append(f"set label {gp_quote(name + ' = tree')} at {n_fit}, graph 0.95 offset 0.5,0 tc rgb 'gray40'")
    plots = [f"{gp_quote(data)} using 1:2 with linespoints lw 2 pt 7 title 'sum tree: sample (per item of 256)'",
             f"{gp_quote(data)} using 1:3 with linespoints lw 2 pt 5 title 'sum tree: one update'",
             f"{gp_quote(data)} using 1:4 with linespoints lw 2 pt 9 title 'replay: sample + copy (per item)'",
             f"{gp_quote(data)} using 1:5 with linespoints lw 2 pt 11 title 'replay: priority update'",
             f"{gp_quote(data)} using 1:6 with lines dt 2 lc rgb 'black' title 'log2(n) through the first point'"]
    return lines, plots


def learner_part(learner):
    rows = learner["rows"]
    best = max(rows, key=lambda r: r["peak_fraction"])
    return {"rows": [{k: r[k] for k in ("width", "batch", "updates_per_s", "gflops", "peak_fraction")} for r in rows],
            "peak_gflops": learner["peak_gflops"], "kernels": learner.get("kernels"),
            "best_peak_fraction": best["peak_fraction"], "best_at": {"width": best["width"], "batch": best["batch"]}}


def learner_plot(fig, learner):
    rows = learner["rows"]
    widths = sorted({r["width"] for r in rows})
    plots = []
    for w in widths:
        pts = sorted((r["batch"], r["gflops"], r["updates_per_s"]) for r in rows if r["width"] == w)
        data = fig.data(f"learner_w{w}.dat", pts)
        plots.append(f"{gp_quote(data)} using 1:2 with linespoints lw 2 pt 7 title '{w} x {w}'")
    lines = ["set logscale x 2", "unset logscale y", "set xlabel 'batch'", "set ylabel 'update GFLOP/s (one thread)'",
             "set key bottom right", "unset arrow", "unset label",
             f"set title 'learner: GFLOP/s against batch and width (peak {learner['peak_gflops']:.0f} GF/s, "
             f"{learner.get('kernels', '')})'",
             f"set arrow from graph 0, first {learner['peak_gflops']} to graph 1, first {learner['peak_gflops']} "
             "nohead dt 2 lc rgb 'black'",
             f"set yrange [0:{1.05 * learner['peak_gflops']}]"]  # the peak line inside the panel (arrows are not clipped)
    return lines, plots


def stack_part(stack):
    out = {}
    for prefix, name in (("", "plain"), ("secure_", "dds_security"), ("nondurable_", "no_fdatasync")):
        counts = sorted(int(k.rsplit("_", 1)[1]) for k in stack if k.startswith(prefix + "ingest_transitions_per_s_"))
        if counts:
            out[name] = {"actors": counts,
                         "ingest_transitions_per_s": [stack[f"{prefix}ingest_transitions_per_s_{n}"] for n in counts],
                         "sampled_items_per_s": [stack[f"{prefix}sampled_items_per_s_{n}"] for n in counts]}
    return out


def stack_plot(fig, part):
    plots = []
    for pt, (name, v) in zip((7, 5, 9), part.items()):
        data = fig.data(f"stack_{name}.dat", list(zip(v["actors"], v["ingest_transitions_per_s"], v["sampled_items_per_s"])))
        plots.append(f"{gp_quote(data)} using 1:2 with linespoints lw 2 pt {pt} title {gp_quote('ingest, ' + name)}")
    lines = ["set logscale x 2", "set logscale y 10", "set xlabel 'slot actors'",
             "set ylabel 'transitions stored per second'", "set key bottom right", "unset arrow", "unset label",
             "set yrange [*:*]", "set title 'stack: replay ingest against actors (a learner beside, no rate limit)'"]
    return lines, plots


def main():
    if len(sys.argv) != 2:
        print("usage: bench/scaling/plot.py DIR", file=sys.stderr)
        sys.exit(2)
    out = sys.argv[1]
    replay, learner, stack = (load(os.path.join(out, f"{n}.json")) for n in ("replay", "learner", "stack"))
    summary = {"benchmark": "scaling"}
    fig = Figures(out, "scaling")
    panels = []
    if replay and replay.get("rows"):
        summary["replay"] = replay_part(replay)
        panels.append(replay_plot(fig, replay))
    if learner and learner.get("rows"):
        summary["learner"] = learner_part(learner)
        panels.append(learner_plot(fig, learner))
    if stack:
        part = stack_part(stack)
        if part:
            summary["stack"] = part
            panels.append(stack_plot(fig, part))
    if panels:
        script = [f"set multiplot layout {len(panels)},1"]
        for lines, plots in panels:
            script += lines + ["plot " + ", \\\n     ".join(plots)]
        script.append("unset multiplot")
        fig.run("scaling.png", f"size 1100,{420 * len(panels)} font ',10'", script)
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
