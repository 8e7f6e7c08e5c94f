#!/usr/bin/env python3
"""Aggregates bench/run paper (bench/paper/run.sh): DIR/TASK/METHOD-seedS/{curve.csv,summary.json}
and DIR/clip/ddpgfd_sparse_demosN-seedS/ into figures, CSVs and one JSON line on stdout.

  aggregate.py DIR

Whatever is in DIR is used: a run without summary.json (running, failed, not started) is
reported as incomplete and left out, so partial results aggregate; every figure and number says
how many seeds it holds ("seeds_done").

Numbers, per task and method:
  final_success       the run's final evaluation (summary.json final_eval_success, 50 noise-free
                      episodes), per seed and the mean over the seeds done
  steps_to_90         env steps of the first curve point with success_rate >= 0.9, per seed
                      (null if none); steps_to_90_mean over the seeds that reached it
                      (reached_90 of seeds_done). Not for bc: its curve's x is updates / 40, not
                      env steps (BC never acts while it learns).
  steps_per_success   summary.json steps_per_success (mean steps of the final evaluation's
                      successful episodes), per seed with final_success > 0;
                      steps_per_success_mean and its ratio to the demonstrations' mean steps
                      (below 1: faster than the teacher)
  final_shaped_mean   summary.json final_eval_mean_shaped, mean over seeds
The demonstrations (per task, DIR/demos/TASK-100.json from bench/paper/demolog.py stats, or the
log itself): their count, mean steps and mean_final_shaped. The demonstrations' shaped level in
the figures is mean_final_shaped: the shaped reward at a demonstration's last step, which is the
step it inserted (a recorded demonstration is a success and its episode ends at the goal). That
is the quantity curve.csv's mean_shaped averages for an evaluation episode that inserts (the
shaped reward at the episode's end), so a method that inserts as the demonstrations do sits on
the line. Without a log or its JSON the level is null and the line is not drawn; the mean steps
then come from a 100-demo run's summary.json (demo_mean_steps).
The demo-count series: clip, DDPGfD sparse, the first N of the 100 demonstrations; N = 100 is
clip's ddpgfd_sparse run ("run": "clip/ddpgfd_sparse", reused, not a run of its own).

Files in DIR:
  shaped_TASK.png   the paper's figure per task: shaped reward at episode end (curve.csv
                    mean_shaped) against env steps, per method the mean over seeds and a band
                    (min-max of the seeds when fewer than 5, else the 10th-90th percentile,
                    linear interpolation; the legend says which), the demonstrations' level and
                    BC's final shaped reward (mean over seeds) as horizontal lines
  success.png       success rate against env steps, one panel per task, same bands; BC's final
                    success as a horizontal line
  demo_count.png    clip: final success and env steps to 90% against the number of
                    demonstrations (per seed and mean)
  curves.csv        long format: task, method, demos, seed, env_step, success_rate, mean_return,
                    mean_shaped (one row per curve point of every run done)
  curves_mean.csv   task, method, demos, env_step, seeds, band, success mean/lo/hi, shaped
                    mean/lo/hi (what the figures draw)
  summary.csv       one row per run done
  claims.md         the paper's claims against these numbers (bench/paper/claims.py: the
                    thresholds that read each claim, a verdict per task and overall), also the
                    JSON line's "claims"
Figures need gnuplot (scripts/setup installs gnuplot-nox), as bench/peg_learning does; without it
they are skipped with a warning and "figures" lists what was written.
"""
import csv
import glob
import json
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import claims  # noqa: E402
import demolog  # noqa: E402
from gnuplot import Figures, gp_quote  # noqa: E402

TASKS = claims.TASKS
METHODS = ["ddpgfd_sparse", "ddpgfd_shaped", "ddpg_sparse", "ddpg_shaped", "bc"]
CURVE_METHODS = [m for m in METHODS if m != "bc"]
DEMOS = 100
DEMO_TASK, DEMO_METHOD, DEMO_SERIES = "clip", "ddpgfd_sparse", [1, 2, 3, 5, 10, 100]
RUN_RE = re.compile(r"^(?P<method>[a-z_]+?)(?:_demos(?P<n>\d+))?-seed(?P<seed>\d+)$")
COLOURS = {"ddpgfd_sparse": "#1f77b4", "ddpgfd_shaped": "#17becf", "ddpg_sparse": "#d62728",
           "ddpg_shaped": "#ff7f0e", "bc": "#2ca02c", "demos": "#000000"}
SUCCESS_LEVEL = 0.9


def percentile(values, p):
    """Linear interpolation between closest ranks (numpy's default)."""
    v = sorted(values)
    pos = (len(v) - 1) * p / 100.0
    lo = math.floor(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def band_of(n):
    """(name, low percentile, high percentile) for n seeds."""
    return ("min-max", 0, 100) if n < 5 else ("10-90 percentile", 10, 90)


def mean(values):
    values = [v for v in values if v is not None]
    return sum(values) / len(values) if values else None


def read_curve(path):
    with open(path) as f:
        return [{"env_step": int(float(r["env_step"])), "success_rate": float(r["success_rate"]),
                 "mean_return": float(r["mean_return"]), "mean_shaped": float(r["mean_shaped"])}
                for r in csv.DictReader(f)]


def steps_to(curve, level=SUCCESS_LEVEL):
    for p in curve:
        if p["success_rate"] >= level:
            return p["env_step"]
    return None


def scan(out):
    """{(task, method, demos): {"done": {seed: run}, "incomplete": [seed]}}; demos is None for the
    main runs (100 demonstrations or none), N for clip's demo-count runs."""
    groups = {}
    for task in TASKS:
        for d in sorted(glob.glob(os.path.join(out, task, "*-seed*"))):
            m = RUN_RE.match(os.path.basename(d))
            if not os.path.isdir(d) or not m or m["method"] not in METHODS:
                continue
            n = int(m["n"]) if m["n"] else None
            if n is not None and (task, m["method"]) != (DEMO_TASK, DEMO_METHOD):
                print(f"paper: {d}: not part of the experiment, ignored", file=sys.stderr)
                continue
            g = groups.setdefault((task, m["method"], n), {"done": {}, "incomplete": []})
            seed = int(m["seed"])
            try:
                with open(os.path.join(d, "summary.json")) as f:
                    summary = json.load(f)
            except (FileNotFoundError, json.JSONDecodeError):
                g["incomplete"].append(seed)
                continue
            try:
                curve = read_curve(os.path.join(d, "curve.csv"))
            except (FileNotFoundError, KeyError, ValueError):
                print(f"paper: {d}: summary.json without a readable curve.csv", file=sys.stderr)
                curve = []
            success = float(summary["final_eval_success"])
            g["done"][seed] = {
                "dir": os.path.relpath(d, out), "seed": seed, "summary": summary, "curve": curve,
                "final_success": success,
                "final_shaped": summary.get("final_eval_mean_shaped"),
                "steps_per_success": summary.get("steps_per_success") if success > 0 else None,
                "steps_to_90": steps_to(curve) if m["method"] != "bc" else None,
                "env_steps": summary.get("env_steps"),
            }
    return groups


def demo_info(out, task, groups):
    info = None
    path_json = os.path.join(out, "demos", f"{task}-{DEMOS}.json")
    path_log = os.path.join(out, "demos", f"{task}-{DEMOS}.lcmlog")
    try:
        with open(path_json) as f:
            info = json.load(f)
    except (FileNotFoundError, json.JSONDecodeError):
        if os.path.exists(path_log):
            try:
                info = demolog.stats(path_log)
            except (OSError, ValueError) as e:
                print(f"paper: {e}", file=sys.stderr)
    if info:
        return {"count": info["count"], "mean_steps": info["mean_steps"],
                "mean_final_shaped": info["mean_final_shaped"], "source": os.path.basename(path_json)
                if os.path.exists(path_json) else os.path.basename(path_log)}
    for method in ("ddpgfd_sparse", "ddpgfd_shaped", "bc"):
        for run in groups.get((task, method, None), {"done": {}})["done"].values():
            if run["summary"].get("demos") == DEMOS:
                return {"count": DEMOS, "mean_steps": run["summary"].get("demo_mean_steps"),
                        "mean_final_shaped": None, "source": run["dir"] + "/summary.json"}
    return None


def per_seed(runs, key):
    return {str(s): runs[s][key] for s in sorted(runs)}


def method_block(group, method, demo_steps):
    runs = group["done"] if group else {}
    block = {"seeds_done": sorted(runs), "incomplete": sorted(group["incomplete"]) if group else [],
             "final_success": per_seed(runs, "final_success"),
             "final_success_mean": mean([r["final_success"] for r in runs.values()]),
             "final_shaped_mean": mean([r["final_shaped"] for r in runs.values()])}
    if method != "bc":
        reached = [r["steps_to_90"] for r in runs.values() if r["steps_to_90"] is not None]
        block.update({"steps_to_90": per_seed(runs, "steps_to_90"), "steps_to_90_mean": mean(reached),
                      "reached_90": len(reached), "env_steps": per_seed(runs, "env_steps")})
    sps = mean([r["steps_per_success"] for r in runs.values()])
    block.update({"steps_per_success": per_seed(runs, "steps_per_success"), "steps_per_success_mean": sps,
                  "steps_per_success_over_demos": sps / demo_steps if sps is not None and demo_steps else None,
                  "wall_s_mean": mean([r["summary"].get("wall_s") for r in runs.values()])})
    return block


def mean_curve(runs):
    """[(env_step, seeds, band, succ mean, lo, hi, shaped mean, lo, hi)] over the runs' curves;
    a point averages the seeds whose curve has it."""
    curves = [r["curve"] for r in runs.values() if r["curve"]]
    if not curves:
        return []
    band, plo, phi = band_of(len(curves))
    points = []
    for step in sorted({p["env_step"] for c in curves for p in c}):
        at = [p for c in curves for p in c if p["env_step"] == step]
        row = [step, len(at), band]
        for key in ("success_rate", "mean_shaped"):
            v = [p[key] for p in at]
            row += [sum(v) / len(v), percentile(v, plo), percentile(v, phi)]
        points.append(row)
    return points


def fmt(v, digits=2):
    return "-" if v is None else f"{v:.{digits}f}"


# Columns of the plot data files: env_step, seeds, then mean, low, high of each quantity.
DAT_COLUMNS = {"success": 3, "shaped": 6}


def curve_plots(fig, task, curves, quantity):
    """Plot clauses for the curve methods: the band (low to high) and the mean of `quantity`."""
    col = DAT_COLUMNS[quantity]
    plots = []
    for method, (points, n) in curves.items():
        if not points:
            continue
        data = fig.data(f"{task}_{method}.dat", [[p[0], p[1]] + p[3:] for p in points])
        c = gp_quote(COLOURS[method])
        plots.append(f"{gp_quote(data)} using 1:{col + 1}:{col + 2} with filledcurves lc rgb {c} notitle")
        plots.append(f"{gp_quote(data)} using 1:{col} with linespoints lw 2 pt 7 ps 0.5 lc rgb {c} "
                     f"title {gp_quote(f'{method} (mean of {n_seeds(n)}, band {points[0][2]})')}")
    return plots


def n_seeds(n):
    return f"{n} seed" + ("" if n == 1 else "s")


def level(value, colour, dt, title):
    return f"{value} with lines lw 2 dt {dt} lc rgb {gp_quote(colour)} title {gp_quote(title)}"


def xrange(curves):
    return f"set xrange [0:{max([p[0] for pts, _ in curves.values() for p in pts] + [1])}]"


def draw(fig, tasks_out, curves_by_task, series):
    common = ["set yrange [0:1.05]", "set xlabel 'environment steps'", "set style fill transparent solid 0.2 noborder"]
    for task, t in tasks_out.items():
        curves = curves_by_task[task]
        plots = curve_plots(fig, task, curves, "shaped")
        if t["demos"] and t["demos"]["mean_final_shaped"] is not None:
            plots.append(level(t["demos"]["mean_final_shaped"], COLOURS["demos"], 2,
                               f"demonstrations ({t['demos']['count']}, shaped reward at insertion, "
                               f"mean {t['demos']['mean_final_shaped']:.2f})"))
        bc = t["methods"]["bc"]
        if bc["final_shaped_mean"] is not None:
            plots.append(level(bc["final_shaped_mean"], COLOURS["bc"], 3,
                               f"bc (final, mean of {n_seeds(len(bc['seeds_done']))}, {bc['final_shaped_mean']:.2f})"))
        if plots:
            fig.run(f"shaped_{task}.png", "size 1000,600", common + [xrange(curves),
                "set key bottom right", "set ylabel 'shaped reward at episode end (noise-free evaluation)'",
                f"set title {gp_quote(f'{task}: shaped reward achieved')}", "plot " + ", ".join(plots)])
    panels = []
    for task, t in tasks_out.items():
        plots = curve_plots(fig, task, curves_by_task[task], "success")
        bc = t["methods"]["bc"]
        if bc["final_success_mean"] is not None:
            plots.append(level(bc["final_success_mean"], COLOURS["bc"], 3,
                               f"bc (final, mean of {n_seeds(len(bc['seeds_done']))})"))
        if plots:
            panels += [xrange(curves_by_task[task]), f"set title {gp_quote(f'{task}: success rate')}",
                       "plot " + ", ".join(plots)]
    if panels:
        n = len(panels) // 3
        rows, cols = (2, 2) if n > 2 else (1, n)
        fig.run("success.png", f"size {700 * cols},{500 * rows} font ',9'", common + [
            "set key bottom right", "set ylabel 'success rate (noise-free evaluation)'",
            f"set multiplot layout {rows},{cols}"] + panels + ["unset multiplot"])
    if series and any(e["seeds_done"] for e in series["series"]):
        seeds = fig.data("demo_count_seeds.dat", [[e["demos"], s, e["final_success"][s], e["steps_to_90"][s]]
                                                   for e in series["series"] for s in e["final_success"]])
        means = fig.data("demo_count_mean.dat", [[e["demos"], e["final_success_mean"], e["steps_to_90_mean"]]
                                                 for e in series["series"] if e["seeds_done"]])
        c = gp_quote(COLOURS[DEMO_METHOD])
        fig.run("demo_count.png", "size 1300,500", [
            "set multiplot layout 1,2", "set logscale x",
            "set xrange [0.8:130]", "set xtics (1, 2, 3, 5, 10, 20, 50, 100)",
            "set xlabel 'demonstrations (the first N of the 100)'", "set key bottom right",
            "set title 'clip, DDPGfD sparse: final success'", "set ylabel 'final success (50 episodes)'",
            "set yrange [0:1.05]",
            f"plot {gp_quote(seeds)} using 1:3 with points pt 6 ps 1.2 lc rgb {c} title 'per seed', "
            f"{gp_quote(means)} using 1:2 with linespoints lw 2 pt 7 lc rgb {c} title 'mean over seeds'",
            "set title 'clip, DDPGfD sparse: env steps to 90% success'",
            "set ylabel 'env steps to the first curve point >= 90%'"] + (
            ["set yrange [0:*]", "set offsets 0, 0, graph 0.1, 0", "set key top left",
             f"plot {gp_quote(seeds)} using 1:4 with points pt 6 ps 1.2 lc rgb {c} "
             "title 'per seed (seeds that never reached 90%: not drawn)', "
             f"{gp_quote(means)} using 1:3 with linespoints lw 2 pt 7 lc rgb {c} "
             "title 'mean of the seeds that reached 90%'"]
            if any(e["reached_90"] for e in series["series"]) else  # gnuplot refuses an all-undefined plot
            ["set yrange [0:1]", "set label 'no seed has reached 90% yet' at graph 0.5, 0.5 center",
             "plot -1 notitle"]) + ["unset multiplot"])


def main(out):
    groups = scan(out)
    tasks_out, curves_by_task, csv_rows, mean_rows = {}, {}, [], []
    for task in TASKS:
        if not (os.path.isdir(os.path.join(out, task)) or
                os.path.exists(os.path.join(out, "demos", f"{task}-{DEMOS}.json"))):
            continue
        demos = demo_info(out, task, groups)
        demo_steps = demos["mean_steps"] if demos else None
        methods, curves = {}, {}
        for method in METHODS:
            g = groups.get((task, method, None))
            methods[method] = method_block(g, method, demo_steps)
            if method in CURVE_METHODS and g and g["done"]:
                points = mean_curve(g["done"])
                curves[method] = (points, len([r for r in g["done"].values() if r["curve"]]))
                mean_rows += [[task, method, DEMOS if method.startswith("ddpgfd") else 0] + p for p in points]
        tasks_out[task] = {"demos": demos, "methods": methods}
        curves_by_task[task] = curves

    series = None
    if any(k[0] == DEMO_TASK for k in groups) or DEMO_TASK in tasks_out:
        counts = sorted(set(DEMO_SERIES) | {k[2] for k in groups if k[2] is not None})
        entries = []
        for n in counts:
            g = groups.get((DEMO_TASK, DEMO_METHOD, None if n == DEMOS else n))
            e = {"demos": n, "run": f"{DEMO_TASK}/{DEMO_METHOD}" + ("" if n == DEMOS else f"_demos{n}"),
                 "reused": n == DEMOS}
            b = method_block(g, DEMO_METHOD, None)
            e.update({k: b[k] for k in ("seeds_done", "incomplete", "final_success", "final_success_mean",
                                        "steps_to_90", "steps_to_90_mean", "reached_90")})
            entries.append(e)
            if n != DEMOS and g and g["done"]:
                mean_rows += [[DEMO_TASK, DEMO_METHOD, n] + p for p in mean_curve(g["done"])]
        series = {"task": DEMO_TASK, "method": DEMO_METHOD, "series": entries}

    done, incomplete = 0, []
    ordered = sorted(groups.items(), key=lambda kv: (TASKS.index(kv[0][0]), METHODS.index(kv[0][1]), kv[0][2] or 0))
    for (task, method, n), g in ordered:
        incomplete += [f"{task}/{method}{'' if n is None else f'_demos{n}'}-seed{s}" for s in g["incomplete"]]
        for s in sorted(g["done"]):
            run = g["done"][s]
            done += 1
            sm = run["summary"]
            demos_used = sm.get("demos", n if n is not None else (0 if method.startswith("ddpg_") else DEMOS))
            for p in run["curve"]:
                csv_rows.append([task, method, demos_used, s, p["env_step"], p["success_rate"], p["mean_return"],
                                 p["mean_shaped"]])
            run["row"] = [task, method, demos_used, s, run["dir"], run["final_success"], run["final_shaped"],
                          run["steps_per_success"], run["steps_to_90"], sm.get("demo_mean_steps"),
                          sm.get("env_steps"), sm.get("updates"), sm.get("updates_per_env_step"), sm.get("wall_s")]

    with open(os.path.join(out, "curves.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["task", "method", "demos", "seed", "env_step", "success_rate", "mean_return", "mean_shaped"])
        w.writerows(csv_rows)
    with open(os.path.join(out, "curves_mean.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["task", "method", "demos", "env_step", "seeds", "band", "success_mean", "success_lo",
                    "success_hi", "shaped_mean", "shaped_lo", "shaped_hi"])
        w.writerows(mean_rows)
    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["task", "method", "demos", "seed", "run", "final_success", "final_shaped", "steps_per_success",
                    "steps_to_90", "demo_mean_steps", "env_steps", "updates", "updates_per_env_step", "wall_s"])
        for _, g in ordered:
            for s in sorted(g["done"]):
                w.writerow(["" if v is None else v for v in g["done"][s]["row"]])

    found = claims.evaluate(tasks_out, series)
    with open(os.path.join(out, "claims.md"), "w") as f:
        f.write(claims.markdown(found))

    fig = Figures(out, "paper")
    draw(fig, tasks_out, curves_by_task, series)

    print(f"{'task':6} {'method':24} {'seeds':>5} {'final success':>13} {'steps to 90% per seed':>24} "
          f"{'steps/success':>13} {'demos':>6}", file=sys.stderr)
    for task, t in tasks_out.items():
        d = t["demos"]["mean_steps"] if t["demos"] else None
        for method, b in t["methods"].items():
            s90 = " ".join("-" if v is None else str(v) for v in b.get("steps_to_90", {}).values()) or "-"
            print(f"{task:6} {method:24} {len(b['seeds_done']):5} {fmt(b['final_success_mean']):>13} {s90:>24} "
                  f"{fmt(b['steps_per_success_mean'], 1):>13} {fmt(d, 1):>6}", file=sys.stderr)
    if series:
        for e in series["series"]:
            s90 = " ".join("-" if v is None else str(v) for v in e["steps_to_90"].values()) or "-"
            print(f"{'clip':6} {'ddpgfd_sparse ' + str(e['demos']) + ' demos':24} {len(e['seeds_done']):5} "
                  f"{fmt(e['final_success_mean']):>13} {s90:>24}", file=sys.stderr)
    for c in found:
        print(f"claim: {c['claim']}: {c['status']} ("
              + ", ".join(f"{task} {t['verdict']}" for task, t in c["tasks"].items()) + ")", file=sys.stderr)
    print(json.dumps({"benchmark": "paper", "runs_done": done, "runs_incomplete": incomplete, "tasks": tasks_out,
                      "demo_count": series, "claims": found, "figures": fig.written}))


if __name__ == "__main__":
    if len(sys.argv) != 2 or not os.path.isdir(sys.argv[1]):
        print("usage: aggregate.py DIR (the --out of bench/run paper)", file=sys.stderr)
        sys.exit(2)
    main(sys.argv[1])
