#!/usr/bin/env python3
"""bench/scaling/plot.py on hand-made inputs (numbers worked out by hand below): the replay's
log_ratio, the learner's best point, the stack's series per variant, the figure when gnuplot is
there, and a missing input left out rather than failing.

  scaling_plot_test.py
"""
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[2]
PLOT = SOURCE / "bench" / "scaling" / "plot.py"
FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what, file=sys.stderr)


def near(a, b, tol=1e-9):
    return abs(a - b) <= tol * max(1.0, abs(b))


def run(out):
    r = subprocess.run([sys.executable, str(PLOT), str(out)], capture_output=True, text=True, check=False)
    check(r.returncode == 0, f"plot.py exit {r.returncode}: {r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


with tempfile.TemporaryDirectory() as tmp:
    out = Path(tmp)
    # Replay: 2^10 and 2^20 items. Tree sampling 10 -> 20 ns: twice the cost for twice log2(n)
    # (10 -> 20 levels), log_ratio (20 / 10) / (20 / 10) = 1.0; replay sampling 100 -> 800 ns:
    # (800 / 100) / 2 = 4.0, the caches' share.
    rows = [{"items": 1024, "tree_sample_ns_per_item": 10.0, "tree_update_ns": 5.0,
             "replay_sample_ns_per_item": 100.0, "replay_priority_update_ns": 20.0},
            {"items": 1048576, "tree_sample_ns_per_item": 20.0, "tree_update_ns": 15.0,
             "replay_sample_ns_per_item": 800.0, "replay_priority_update_ns": 40.0}]
    (out / "replay.json").write_text(json.dumps({"rows": rows, "caches_bytes": {"L2": 1048576}}))
    # Learner: the best peak_fraction is width 256, batch 512 (0.6).
    grid = [{"width": w, "batch": b, "updates_per_s": 1.0, "gflops": f * 200, "peak_fraction": f}
            for w, b, f in ((64, 64, 0.2), (64, 512, 0.3), (256, 64, 0.4), (256, 512, 0.6))]
    (out / "learner.json").write_text(json.dumps({"rows": grid, "peak_gflops": 200.0, "kernels": "x86-64-v4"}))
    # Stack: bench_stack's flat keys, actors 1 and 4 (given out of order), two variants.
    (out / "stack.json").write_text(json.dumps({
        "ingest_transitions_per_s_4": 4000.0, "ingest_transitions_per_s_1": 1000.0,
        "sampled_items_per_s_4": 40.0, "sampled_items_per_s_1": 10.0,
        "secure_ingest_transitions_per_s_1": 900.0, "secure_sampled_items_per_s_1": 9.0,
        "stack_updates_per_s": 123.0}))
    s = run(out)
    check(s["benchmark"] == "scaling", "benchmark name")
    lr = s["replay"]["log_ratio"]
    check(near(lr["tree_sample_ns_per_item"], 1.0), f"tree log_ratio {lr['tree_sample_ns_per_item']} != 1.0")
    check(near(lr["replay_sample_ns_per_item"], 4.0), f"replay log_ratio {lr['replay_sample_ns_per_item']} != 4.0")
    check(near(lr["tree_update_ns"], 1.5), f"update log_ratio {lr['tree_update_ns']} != (15/5)/2 = 1.5")
    check(s["replay"]["items"] == [1024, 1048576], "items")
    check(near(s["learner"]["best_peak_fraction"], 0.6) and s["learner"]["best_at"] == {"width": 256, "batch": 512},
          f"learner best {s['learner']}")
    check(s["stack"]["plain"] == {"actors": [1, 4], "ingest_transitions_per_s": [1000.0, 4000.0],
                                  "sampled_items_per_s": [10.0, 40.0]}, f"stack plain {s['stack'].get('plain')}")
    check(s["stack"]["dds_security"]["actors"] == [1], "stack secure")
    check("no_fdatasync" not in s["stack"], "a variant without data is left out")
    if shutil.which("gnuplot"):
        check((out / "scaling.png").stat().st_size > 10000, "scaling.png drawn")
    # A missing input: its part is left out, the rest still reported.
    (out / "stack.json").unlink()
    s = run(out)
    check("stack" not in s and "replay" in s and "learner" in s, f"parts without stack.json: {sorted(s)}")

if FAILURES:
    print(f"{len(FAILURES)} failure(s)", file=sys.stderr)
    sys.exit(1)
print("scaling_plot_test: all checks passed")
