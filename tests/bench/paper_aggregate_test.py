#!/usr/bin/env python3
"""bench/paper without the C++ build: aggregate.py on a hand-made --out directory (numbers worked
out by hand below), demolog.py on a hand-encoded demonstration log, and run.sh's wiring against a
fake `ddpgfd` (which runs, with which flags, the demo-count series' prefix logs and the reuse of
clip's 100-demo run, resuming). Fast (a few seconds); gnuplot only for the figure checks.

  paper_aggregate_test.py
"""
import csv
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[2]
PAPER = SOURCE / "bench" / "paper"
sys.path.insert(0, str(PAPER))
import claims  # noqa: E402
import demolog  # noqa: E402

FAILURES = []

# An LCM demonstration log (msgs/demo_log.h), the encoder half of demolog.py's decoder; also
# pasted into the fake ddpgfd below.
ENCODER = textwrap.dedent('''
    import struct
    def lcm_event(number, channel, data):
        c = channel.encode()
        return struct.pack(">IqqII", 0xEDA1DA01, number, 1000 + number, len(c), len(data)) + c + data
    def lcm_string(s):
        b = s.encode() + b"\\0"
        return struct.pack(">i", len(b)) + b
    def report(episode, task, steps, final_shaped, shaped_return):
        return (b"FPRINT00" + struct.pack(">qqiqb", 0, episode, -1, episode, 0) + lcm_string(task)
                + lcm_string("sparse") + struct.pack(">qifffbif", -1, steps, 10.0, shaped_return, final_shaped, 1,
                                                     steps, 0.0))
    def demo_log(path, task, episodes):  # episodes: [(steps, final_shaped, shaped_return)]
        with open(path, "wb") as f:
            for i, (steps, final, ret) in enumerate(episodes):
                f.write(lcm_event(2 * i, "EPISODE_REPORT", report(i, task, steps, final, ret)))
                f.write(lcm_event(2 * i + 1, "TRANSITIONS", bytes([i]) * (40 + steps)))
''')
exec(ENCODER)  # noqa: S102 -- defines demo_log, as the fake ddpgfd does


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print(f"FAIL: {what}", file=sys.stderr)


def close(a, b, what, tol=1e-6):
    check(a is not None and abs(a - b) <= tol, f"{what}: {a} != {b}")


def write_run(out, rel, curve, summary=None):
    """curve: [(env_step, success_rate, mean_shaped)]; summary: None for a run that has not ended."""
    d = out / rel
    d.mkdir(parents=True)
    with open(d / "curve.csv", "w") as f:
        f.write("env_step,success_rate,mean_return,mean_shaped\n")
        for step, success, shaped in curve:
            f.write(f"{step},{success},{10 * success},{shaped}\n")
    if summary is not None:
        s = {"final_eval_mean_return": 0.0, "final_eval_episodes": 50, "demo_success": 1.0, "env_steps": 300,
             "updates": 12000, "updates_per_env_step": 40.0, "wall_s": 60.0, "config": {}}
        s.update(summary)
        (d / "summary.json").write_text(json.dumps(s))


def summary(success, shaped, sps, demos=100, demo_steps=24.0):
    return {"final_eval_success": success, "final_eval_mean_shaped": shaped, "steps_per_success": sps,
            "demos": demos, "demo_mean_steps": demo_steps}


def make_out(out):
    (out / "demos").mkdir(parents=True)
    (out / "demos" / "peg-100.json").write_text(json.dumps({"count": 100, "mean_steps": 24.0,
                                                             "mean_final_shaped": 0.93}))
    # peg, DDPGfD sparse: seed 1 reaches 90% at 200, seed 2 at 300 (0.9 counts), seed 3 still running.
    write_run(out, "peg/ddpgfd_sparse-seed1", [(0, 0.0, 0.1), (100, 0.5, 0.5), (200, 0.95, 0.9), (300, 1.0, 1.0)],
              summary(1.0, 1.0, 9.0))
    write_run(out, "peg/ddpgfd_sparse-seed2", [(0, 0.0, 0.3), (100, 0.2, 0.7), (200, 0.85, 0.8), (300, 0.9, 0.9)],
              summary(0.96, 0.95, 11.0))
    write_run(out, "peg/ddpgfd_sparse-seed3", [(0, 0.0, 0.2)])  # no summary.json: incomplete
    write_run(out, "peg/ddpg_sparse-seed1", [(0, 0.0, 0.1), (100, 0.0, 0.1)], summary(0.0, 0.1, 0.0, 0, 0.0))
    write_run(out, "peg/bc-seed1", [(0, 0.5, 0.7)], summary(0.6, 0.8, 25.0))
    write_run(out, "peg/bc-seed2", [(0, 0.7, 0.9)], summary(0.8, 0.9, 27.0))
    # 5 seeds: the band is the 10th-90th percentile. Shaped at 100: 0, .1, .2, .3, 1 ->
    # mean .32, p10 = 0 + .4 * .1 = .04, p90 = .3 + .6 * .7 = .72.
    for seed, shaped in enumerate([0.3, 0.0, 1.0, 0.1, 0.2], start=1):
        write_run(out, f"peg/ddpg_shaped-seed{seed}", [(0, 0.0, 0.0), (100, 0.0, shaped)],
                  summary(0.0, shaped, 0.0, 0, 0.0))
    (out / "peg" / "ddpgfd_sparse_demos5-seed1").mkdir()  # not part of the experiment: ignored
    (out / "peg" / "notes.txt").write_text("not a run")
    # clip: no demos JSON, the level comes from the log: 3 demonstrations, steps 20/30/25 (mean
    # 25), final shaped .9/1/.95 (mean .95).
    demo_log(out / "demos" / "clip-100.lcmlog", "clip", [(20, 0.9, 5.0), (30, 1.0, 6.0), (25, 0.95, 7.0)])
    write_run(out, "clip/ddpgfd_sparse-seed1", [(0, 0.0, 0.1), (1000, 0.9, 0.9)], summary(1.0, 0.95, 8.0, 100, 25.0))
    write_run(out, "clip/ddpgfd_sparse-seed2", [(0, 0.0, 0.1), (1000, 0.5, 0.5), (2000, 0.92, 0.9)],
              summary(0.94, 0.9, 10.0, 100, 25.0))
    write_run(out, "clip/ddpgfd_sparse_demos10-seed1", [(0, 0.0, 0.1), (1000, 0.4, 0.4)], summary(0.3, 0.5, 12.0, 10))
    write_run(out, "clip/ddpgfd_sparse_demos10-seed2", [(0, 0.0, 0.1), (1000, 0.95, 0.9)], summary(0.9, 0.9, 9.0, 10))
    write_run(out, "clip/ddpgfd_sparse_demos1-seed1", [(0, 0.0, 0.1)], summary(0.0, 0.1, 0.0, 1))


def aggregate(out):
    r = subprocess.run([sys.executable, str(PAPER / "aggregate.py"), str(out)], capture_output=True, text=True,
                       timeout=60)
    if r.returncode != 0 or not r.stdout.strip():
        sys.exit(f"FAIL: aggregate.py {out}: exit {r.returncode}: {r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_aggregate(tmp):
    out = tmp / "out"
    make_out(out)
    j = aggregate(out)
    check(j.get("benchmark") == "paper", "benchmark name")
    check(j["runs_done"] == 15, f"runs_done {j['runs_done']} != 15")
    check(j["runs_incomplete"] == ["peg/ddpgfd_sparse-seed3"], f"runs_incomplete {j['runs_incomplete']}")
    check(sorted(j["tasks"]) == ["clip", "peg"], f"tasks {sorted(j['tasks'])}")
    peg = j["tasks"]["peg"]
    check(peg["demos"]["mean_steps"] == 24.0 and peg["demos"]["mean_final_shaped"] == 0.93, f"peg demos {peg['demos']}")
    m = peg["methods"]["ddpgfd_sparse"]
    check(m["seeds_done"] == [1, 2] and m["incomplete"] == [3], f"seeds {m['seeds_done']} {m['incomplete']}")
    check(m["final_success"] == {"1": 1.0, "2": 0.96}, f"final_success {m['final_success']}")
    close(m["final_success_mean"], 0.98, "peg ddpgfd_sparse final success mean")
    close(m["final_shaped_mean"], 0.975, "peg ddpgfd_sparse final shaped mean")
    check(m["steps_to_90"] == {"1": 200, "2": 300}, f"steps_to_90 {m['steps_to_90']}")
    close(m["steps_to_90_mean"], 250.0, "steps_to_90_mean")
    check(m["reached_90"] == 2, "reached_90")
    check(m["steps_per_success"] == {"1": 9.0, "2": 11.0}, f"steps_per_success {m['steps_per_success']}")
    close(m["steps_per_success_mean"], 10.0, "steps_per_success_mean")
    close(m["steps_per_success_over_demos"], 10.0 / 24.0, "steps per success over the demonstrations'")
    d = peg["methods"]["ddpg_sparse"]
    check(d["steps_to_90"] == {"1": None} and d["steps_to_90_mean"] is None and d["reached_90"] == 0,
          f"never reached: {d}")
    check(d["steps_per_success"] == {"1": None} and d["steps_per_success_mean"] is None, "no successes: no steps")
    b = peg["methods"]["bc"]
    close(b["final_success_mean"], 0.7, "bc final success")
    close(b["final_shaped_mean"], 0.85, "bc shaped level")
    close(b["steps_per_success_mean"], 26.0, "bc steps per success")
    check("steps_to_90" not in b, "bc has no env steps to 90%")
    e = peg["methods"]["ddpgfd_shaped"]
    check(e["seeds_done"] == [] and e["final_success_mean"] is None, f"a method not run: {e}")
    check(len(peg["methods"]["ddpg_shaped"]["seeds_done"]) == 5, "5 ddpg_shaped seeds")

    clip = j["tasks"]["clip"]
    check(clip["demos"]["count"] == 3 and clip["demos"]["mean_steps"] == 25.0,
          f"clip demos from the log {clip['demos']}")
    close(clip["demos"]["mean_final_shaped"], 0.95, "clip demos' shaped level", 1e-6)
    close(clip["methods"]["ddpgfd_sparse"]["steps_per_success_over_demos"], 9.0 / 25.0, "clip steps over demos'")

    s = {e["demos"]: e for e in j["demo_count"]["series"]}
    check(sorted(s) == [1, 2, 3, 5, 10, 100], f"series counts {sorted(s)}")
    check(s[100]["reused"] and s[100]["run"] == "clip/ddpgfd_sparse", f"100 is clip's ddpgfd_sparse run: {s[100]}")
    check(s[100]["final_success"] == {"1": 1.0, "2": 0.94}, f"series 100 {s[100]['final_success']}")
    close(s[100]["final_success_mean"], 0.97, "series 100 mean")
    check(s[100]["steps_to_90"] == {"1": 1000, "2": 2000}, f"series 100 steps {s[100]['steps_to_90']}")
    close(s[100]["steps_to_90_mean"], 1500.0, "series 100 steps mean")
    check(s[100]["final_success"] == clip["methods"]["ddpgfd_sparse"]["final_success"], "the same runs")
    close(s[10]["final_success_mean"], 0.6, "series 10 mean")
    check(s[10]["steps_to_90"] == {"1": None, "2": 1000} and s[10]["reached_90"] == 1, f"series 10 {s[10]}")
    close(s[10]["steps_to_90_mean"], 1000.0, "series 10 steps mean (seeds that reached)")
    check(s[1]["seeds_done"] == [1] and s[1]["final_success_mean"] == 0.0, f"series 1 {s[1]}")
    check(s[2]["seeds_done"] == [] and s[2]["final_success_mean"] is None, f"series 2 not run {s[2]}")
    check(not s[10]["reused"] and s[10]["run"] == "clip/ddpgfd_sparse_demos10", "series 10 run")

    with open(out / "summary.csv") as f:
        rows = list(csv.DictReader(f))
    check(len(rows) == 15, f"summary.csv rows {len(rows)}")
    check(any(r["run"] == "clip/ddpgfd_sparse_demos10-seed2" and r["steps_to_90"] == "1000" for r in rows),
          "summary.csv demo-count row")
    with open(out / "curves.csv") as f:
        rows = list(csv.DictReader(f))
    check(len(rows) == 4 + 4 + 2 + 1 + 1 + 10 + 2 + 3 + 2 + 2 + 1, f"curves.csv rows {len(rows)}")
    with open(out / "curves_mean.csv") as f:
        rows = {(r["task"], r["method"], r["demos"], r["env_step"]): r for r in csv.DictReader(f)}
    r = rows.get(("peg", "ddpgfd_sparse", "100", "100"))
    check(r is not None and r["band"] == "min-max" and r["seeds"] == "2", f"peg ddpgfd_sparse at 100: {r}")
    if r:
        for key, v in [("success_mean", 0.35), ("success_lo", 0.2), ("success_hi", 0.5), ("shaped_mean", 0.6),
                       ("shaped_lo", 0.5), ("shaped_hi", 0.7)]:
            close(float(r[key]), v, f"peg ddpgfd_sparse at 100 {key}")
    r = rows.get(("peg", "ddpg_shaped", "0", "100"))
    check(r is not None and r["band"] == "10-90 percentile" and r["seeds"] == "5", f"ddpg_shaped at 100: {r}")
    if r:
        for key, v in [("shaped_mean", 0.32), ("shaped_lo", 0.04), ("shaped_hi", 0.72)]:
            close(float(r[key]), v, f"ddpg_shaped at 100 {key}")

    figures = ["shaped_peg.png", "shaped_clip.png", "success.png", "demo_count.png"]
    if shutil.which("gnuplot"):
        check(sorted(j["figures"]) == sorted(figures), f"figures {j['figures']}")
        for png in figures:
            p = out / png
            check(p.exists() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{png} is a PNG")
        # What the figures draw at env step 100 for peg's ddpgfd_sparse: the shaped mean .6 in a
        # band .5-.7 (seeds 1 and 2), the success mean .35 in .2-.5.
        for gp, want in [("shaped_peg.gp", (0.6, 0.5, 0.7)), ("success.gp", (0.35, 0.2, 0.5))]:
            script = (out / "plot" / gp).read_text()
            dat = re.search(r"'([^']*peg_ddpgfd_sparse\.dat)' using 1:(\d+):(\d+) with filledcurves", script)
            line = re.search(r"'([^']*peg_ddpgfd_sparse\.dat)' using 1:(\d+) with linespoints", script)
            check(dat is not None and line is not None, f"{gp}: peg ddpgfd_sparse band and mean")
            if dat and line:
                rows = [r.split() for r in Path(dat[1]).read_text().splitlines()]
                at = next(r for r in rows if r[0] == "100")
                got = tuple(float(at[int(c) - 1]) for c in (line[2], dat[2], dat[3]))
                check(all(abs(a - b) < 1e-9 for a, b in zip(got, want)), f"{gp} draws {got}, not {want}")
    else:
        print("paper_aggregate_test: no gnuplot, figure files not checked", file=sys.stderr)

    # Gnuplot refuses a plot whose points are all undefined: no seed of the series at 90% yet.
    none = tmp / "none"
    write_run(none, "clip/ddpgfd_sparse_demos1-seed1", [(0, 0.0, 0.1)], summary(0.0, 0.1, 0.0, 1))
    j = aggregate(none)
    check(j["demo_count"]["series"][0]["reached_90"] == 0, "series 1 never reached")
    if shutil.which("gnuplot"):
        check("demo_count.png" in j["figures"], f"demo_count.png with no seed at 90%: {j['figures']}")

    empty = tmp / "empty"
    empty.mkdir()
    j = aggregate(empty)
    check(j.get("tasks") == {} and j.get("demo_count") is None and j.get("runs_done") == 0, f"empty dir: {j}")
    check({c["id"]: c["status"] for c in j["claims"]} == {c: "not measured" for c in CLAIM_IDS},
          f"no runs, no claim measured: {j['claims']}")


CLAIM_IDS = ["ddpgfd_sparse_solves", "ddpg_sparse_fails", "sparse_matches_shaped", "ddpgfd_beats_ddpg",
             "faster_than_demos", "bc_poor", "one_demo_suffices"]


def block(finals, steps_to_90=None, run_steps=100000, over_demos=None, demo_steps=25.0):
    """A method block as aggregate.py makes it, for seeds 1..len(finals)."""
    seeds = [str(i) for i in range(1, len(finals) + 1)]
    b = {"seeds_done": list(range(1, len(finals) + 1)), "final_success": dict(zip(seeds, finals)),
         "final_success_mean": sum(finals) / len(finals) if finals else None,
         "steps_to_90": dict(zip(seeds, steps_to_90 or [None] * len(finals))),
         "env_steps": {s: run_steps for s in seeds}, "steps_per_success_over_demos": over_demos,
         "steps_per_success_mean": over_demos * demo_steps if over_demos is not None else None}
    return b


def test_claims(tmp):
    """claims.evaluate on hand-made blocks; every verdict below worked out from claims.py's
    thresholds by hand."""
    def task(**changes):
        m = {"ddpgfd_sparse": block([1.0, 0.96, 0.95], over_demos=0.4),  # 0.95 counts as solved
             "ddpg_sparse": block([0.0, 0.05, 0.1]),                     # mean 0.05 <= 0.10: fails
             # shaped mean .967 vs sparse .97: within 0.10. To 90%: (10 k + 20 k + a whole
             # 100 k run) / 3 = 43.3 k <= 0.8 x DDPG's (60 + 80 + 100) / 3 = 80 k: beats DDPG.
             "ddpgfd_shaped": block([1.0, 1.0, 0.9], [10000, 20000, None]),
             "ddpg_shaped": block([0.9, 1.0, 0.95], [60000, 80000, None]),
             "bc": block([0.5, 0.6, 0.7])}                                # .6 <= .97 - .30: poor
        m.update(changes)
        return {"demos": None, "methods": m}
    tasks_out = {
        "peg": task(),
        # drive: a seed at 0.94 is not solved; shaped .5 is not sparse's .96 and loses to DDPG's .95.
        "drive": task(ddpgfd_sparse=block([1.0, 0.94, 0.95], over_demos=0.4),
                      ddpgfd_shaped=block([0.5, 0.5, 0.5], [None] * 3)),
        # clip: finals within 0.10, 50 k to 90% > 0.8 x 55 k = 44 k: not beaten.
        "clip": task(ddpgfd_shaped=block([1.0, 1.0, 1.0], [50000] * 3), ddpg_shaped=block([1.0, 1.0, 1.0], [55000] * 3)),
        # cable: DDPG shaped .5: DDPGfD's .967 is more than 0.10 above; BC has 2 seeds of 3.
        "cable": task(ddpg_shaped=block([0.5, 0.5, 0.5]), bc=block([0.5, 0.6])),
    }
    for t in tasks_out.values():  # 0.6x the demonstrations' steps: 1.7x faster, not 2x
        t["methods"]["ddpgfd_sparse"]["steps_per_success_over_demos"] = 0.6
    series = {"series": [{"demos": 1, "seeds_done": [1, 2, 3], "final_success_mean": 0.95}]}
    got = {c["id"]: c for c in claims.evaluate(tasks_out, series)}
    check(list(got) == CLAIM_IDS, f"claims {list(got)}")

    def verdicts(cid):
        return {t: v["verdict"] for t, v in got[cid]["tasks"].items()}
    want = {
        "ddpgfd_sparse_solves": ("partly", {"peg": "yes", "drive": "no", "clip": "yes", "cable": "yes"}),
        "ddpg_sparse_fails": ("reproduced", {t: "yes" for t in claims.TASKS}),
        "sparse_matches_shaped": ("partly", {"peg": "yes", "drive": "no", "clip": "yes", "cable": "yes"}),
        "ddpgfd_beats_ddpg": ("partly", {"peg": "yes", "drive": "no", "clip": "no", "cable": "yes"}),
        "faster_than_demos": ("not reproduced", {t: "no" for t in claims.TASKS}),
        "bc_poor": ("incomplete", {"peg": "yes", "drive": "yes", "clip": "yes", "cable": "pending"}),
        "one_demo_suffices": ("reproduced", {"clip": "yes"}),
    }
    for cid, (status, per_task) in want.items():
        check(got[cid]["status"] == status, f"{cid}: status {got[cid]['status']}, not {status}")
        check(verdicts(cid) == per_task, f"{cid}: {verdicts(cid)}, not {per_task}")
    check(got["bc_poor"]["tasks"]["cable"]["seeds"] == 2, "pending says how many seeds are done")
    check("43,333 vs 80,000" in got["ddpgfd_beats_ddpg"]["tasks"]["peg"]["measured"],
          f"censored steps to 90%: {got['ddpgfd_beats_ddpg']['tasks']['peg']['measured']}")
    check("1.7x faster" in got["faster_than_demos"]["tasks"]["peg"]["measured"],
          f"speed-up: {got['faster_than_demos']['tasks']['peg']['measured']}")
    # Boundaries just off: 1 demonstration at 0.89 does not suffice; 2 seeds are not a verdict.
    for seeds, mean_success, verdict in [([1, 2, 3], 0.89, "no"), ([1, 2], 1.0, "pending")]:
        s = {"series": [{"demos": 1, "seeds_done": seeds, "final_success_mean": mean_success}]}
        c = claims.evaluate(tasks_out, s)[-1]
        check(c["tasks"]["clip"]["verdict"] == verdict, f"1 demo, {seeds} at {mean_success}: {c}")

    table = claims.markdown(claims.evaluate({"peg": task()}, None)).splitlines()
    check(len(table) == 2 + len(CLAIM_IDS), f"markdown rows {len(table)}")
    check(table[2].startswith("| DDPGfD with the sparse reward solves all four tasks | incomplete | yes: ")
          and table[2].endswith("| not run | not run | not run |"), f"markdown row {table[2]}")
    check("(3 seeds)" in table[2], f"markdown row {table[2]}")
    one = claims.markdown(claims.evaluate({"peg": task(ddpgfd_sparse=block([1.0]))}, None)).splitlines()
    check("pending: final success 100% (1 seed) |" in one[2], f"one seed: {one[2]}")

    # aggregate.py writes the same table and puts the claims in its JSON line.
    out = tmp / "out"
    make_out(out)
    j = aggregate(out)
    c = {c["id"]: c for c in j["claims"]}
    check(list(c) == CLAIM_IDS, f"aggregate's claims {list(c)}")
    # clip's DDPGfD sparse: 2 seeds done (1.0, 0.94): pending, with the numbers so far.
    check(c["ddpgfd_sparse_solves"]["tasks"]["clip"] == {"verdict": "pending", "measured": "final success 100%, 94%",
                                                          "seeds": 2}, f"clip solves {c['ddpgfd_sparse_solves']}")
    check((out / "claims.md").read_text() == claims.markdown(j["claims"]), "claims.md is the JSON's claims")


def test_demolog(tmp):
    log = tmp / "d.lcmlog"
    demo_log(log, "peg", [(20, 0.9, 5.0), (30, 1.0, 6.0), (25, 0.95, 7.0)])
    st = demolog.stats(str(log))
    check(st["count"] == 3 and st["mean_steps"] == 25.0 and st["task"] == "peg", f"stats {st}")
    close(st["mean_shaped_return"], 6.0, "mean shaped return")
    demolog.prefix(str(log), 2, str(tmp / "d2.lcmlog"))
    data = (tmp / "d2.lcmlog").read_bytes()
    check(log.read_bytes().startswith(data), "the prefix is the log's first bytes")
    st = demolog.stats(str(tmp / "d2.lcmlog"))
    check(st["count"] == 2 and st["mean_steps"] == 25.0, f"prefix stats {st}")
    check([c for _, _, c, _ in demolog.events(str(tmp / "d2.lcmlog"))] == ["EPISODE_REPORT", "TRANSITIONS"] * 2,
          "prefix: whole episodes")
    try:
        demolog.prefix(str(log), 4, str(tmp / "d4.lcmlog"))
        check(False, "prefix beyond the log must fail")
    except ValueError:
        pass
    (tmp / "bad.lcmlog").write_bytes(b"junk" * 10)
    try:
        demolog.stats(str(tmp / "bad.lcmlog"))
        check(False, "a log without sync words must fail")
    except ValueError:
        pass


FAKE_DDPGFD = '''#!{python}
import json, os, sys
{encoder}
argv = sys.argv[1:]
opt = lambda k: argv[argv.index(k) + 1] if k in argv else None
with open(os.environ["FAKE_CALLS"], "a") as f:
    f.write(json.dumps(argv) + "\\n")
if argv[0] == "demos":
    demo_log(opt("--out"), opt("--task"), [(20 + i % 7, 0.9, 5.0) for i in range(int(opt("--count")))])
elif argv[0] == "train":
    out = opt("--out")
    os.makedirs(out)
    with open(out + "/curve.csv", "w") as f:
        f.write("env_step,success_rate,mean_return,mean_shaped\\n0,0,0,0.1\\n100,0.95,9.5,0.9\\n")
    json.dump({{"final_eval_success": 0.9, "final_eval_mean_shaped": 0.9, "steps_per_success": 10.0,
               "demos": 0, "demo_mean_steps": 0.0, "env_steps": 100, "updates": 4000, "wall_s": 1.0}},
              open(out + "/summary.json", "w"))
'''


def test_run_sh(tmp):
    build = tmp / "build"
    (build / "tools").mkdir(parents=True)
    fake = build / "tools" / "ddpgfd"
    fake.write_text(FAKE_DDPGFD.format(python=sys.executable, encoder=ENCODER))
    fake.chmod(0o755)
    calls = tmp / "calls.jsonl"
    out = tmp / "paper"
    env = dict(os.environ, FAKE_CALLS=str(calls))

    def run(*args):
        r = subprocess.run(["bash", str(PAPER / "run.sh"), str(build), "--out", str(out), "--jobs", "2", *args],
                           capture_output=True, text=True, timeout=120, env=env, cwd=SOURCE)
        check(r.returncode == 0, f"run.sh {args}: exit {r.returncode}: {r.stderr[-2000:]}")
        got = [json.loads(line) for line in calls.read_text().splitlines()] if calls.exists() else []
        calls.unlink(missing_ok=True)
        return r, got

    r, got = run("--seeds", "1")
    demos = [c for c in got if c[0] == "demos"]
    trains = {c[c.index("--out") + 1][len(str(out)) + 1:]: c for c in got if c[0] == "train"}
    check(sorted(c[c.index("--task") + 1] for c in demos) == ["cable", "clip", "drive", "peg"], f"demos {demos}")
    check(all(c[c.index("--count") + 1] == "100" and c[c.index("--seed") + 1] == "7" for c in demos), "100, seed 7")
    want = {f"{t}/{m}-seed1" for t in ["peg", "drive", "clip", "cable"]
            for m in ["ddpgfd_sparse", "ddpgfd_shaped", "ddpg_sparse", "ddpg_shaped", "bc"]}
    want |= {f"clip/ddpgfd_sparse_demos{n}-seed1" for n in [1, 2, 3, 5, 10]}
    check(set(trains) == want, f"runs: extra {set(trains) - want}, missing {want - set(trains)}")
    for name, c in trains.items():
        # No tuning flags but the paper's method pinned: no behaviour-cloning term (peg's default
        # has one) and the experiment's 100,000 env steps (peg's default run is 40,000).
        flags = [a for a in c if a.startswith("--")]
        check(not any(a.startswith(("--learner.", "--updates-per-step", "--env-steps", "--eval-every", "--hidden",
                                    "--batch", "--noise")) and a not in ("--learner.bc_weight", "--env-steps")
                      for a in flags), f"{name}: tuning flags {flags}")
        check(flags.count("--learner.bc_weight") == 1 and c[c.index("--learner.bc_weight") + 1] == "0",
              f"{name}: the paper's method (--learner.bc_weight 0) pinned: {c}")
        check(flags.count("--env-steps") == 1 and c[c.index("--env-steps") + 1] == "100000",
              f"{name}: 100,000 env steps pinned: {c}")
        check(c[c.index("--task") + 1] == name.split("/")[0] and c[c.index("--seed") + 1] == "1", f"{name}: {c}")
    c = trains["clip/ddpgfd_sparse_demos2-seed1"]
    check(c[c.index("--demos") + 1] == f"{out}/demos/clip-2.lcmlog" and c[c.index("--reward") + 1] == "sparse",
          f"demo-count run {c}")
    check(demolog.stats(f"{out}/demos/clip-2.lcmlog")["count"] == 2, "clip-2.lcmlog holds 2 demonstrations")
    check(not (out / "demos" / "clip-100.lcmlog.tmp").exists(), "no temporary logs left")
    c = trains["peg/ddpg_shaped-seed1"]
    check("--no-demos" in c and c[c.index("--reward") + 1] == "shaped", f"ddpg_shaped {c}")
    c = trains["drive/bc-seed1"]
    check(c[c.index("--algo") + 1] == "bc" and c[c.index("--demos") + 1] == f"{out}/demos/drive-100.lcmlog",
          f"bc {c}")
    c = trains["cable/ddpgfd_shaped-seed1"]
    check(c[c.index("--reward") + 1] == "shaped" and c[c.index("--demos") + 1] == f"{out}/demos/cable-100.lcmlog",
          f"ddpgfd_shaped {c}")
    j = json.loads(r.stdout.strip().splitlines()[-1])
    check(j["runs_done"] == 25, f"aggregate after the run: {j['runs_done']}")
    check([e["demos"] for e in j["demo_count"]["series"] if e["seeds_done"] == [1]] == [1, 2, 3, 5, 10, 100],
          "the series after the run")

    # Again, one more seed and --env-steps: seed 1 is not run again, nothing is recorded again.
    r, got = run("--seeds", "1 2", "--tasks", "clip", "--methods", "demo_count", "--env-steps", "300")
    trains = {c[c.index("--out") + 1][len(str(out)) + 1:]: c for c in got if c[0] == "train"}
    check(not [c for c in got if c[0] == "demos"], "demonstrations recorded once")
    want = {f"clip/ddpgfd_sparse_demos{n}-seed2" for n in [1, 2, 3, 5, 10]} | {"clip/ddpgfd_sparse-seed2"}
    check(set(trains) == want, f"resumed runs: extra {set(trains) - want}, missing {want - set(trains)}")
    check(all(c.count("--env-steps") == 1 and c[c.index("--env-steps") + 1] == "300" for c in trains.values()),
          "--env-steps given replaces the experiment's 100,000")
    check("already done" in r.stderr, "finished runs are reported and skipped")

    r = subprocess.run(["bash", str(PAPER / "run.sh"), str(build), "--out", str(out), "--tasks", "slot"],
                       capture_output=True, text=True, timeout=30, env=env)
    check(r.returncode == 2, "an unknown task is refused")


def main():
    with tempfile.TemporaryDirectory(prefix="paper_aggregate_test.") as tmp:
        tmp = Path(tmp)
        for test in (test_demolog, test_aggregate, test_claims, test_run_sh):
            (tmp / test.__name__).mkdir()
            test(tmp / test.__name__)
    if FAILURES:
        print(f"paper_aggregate_test: {len(FAILURES)} failures", file=sys.stderr)
        return 1
    print("paper_aggregate_test: all passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
