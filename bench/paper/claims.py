"""The paper's claims, checked against the experiment's numbers (aggregate.py's per-task method
blocks and the demo-count series): each claim per task is "yes" (our runs show it), "no" (they
do not) or "pending" (fewer than MIN_SEEDS seeds done of a method it compares), and overall
"reproduced" (yes on every task it is about), "not reproduced" (no on every one), "partly" (some
of each), "incomplete" (some task still pending, the others shown) or "not measured" (no run
at all).

The paper states its claims in words; the thresholds below are our reading of them, written
down so that the verdict is a computation and not a judgement made after seeing the numbers:
  ddpgfd_sparse_solves   "solves": every seed's final success (50 noise-free episodes) >= 0.95,
                         the experiment issue's goal
  ddpg_sparse_fails      "fails": mean final success <= 0.10
  sparse_matches_shaped  "about as well": mean final successes within 0.10
  ddpgfd_beats_ddpg      with the shaped reward, DDPGfD's mean final success is DDPG's + 0.10 or
                         more; or they are within 0.10 and DDPGfD reaches 90% success in at most
                         0.8x DDPG's env steps (mean over seeds; a seed that never reached 90%
                         counts as its whole run, so never reaching is the slowest possible)
  faster_than_demos      "2-4x faster": DDPGfD sparse's mean steps per insertion <= 0.5x the
                         demonstrations' mean steps (more than 4x also counts: at least as fast
                         as claimed)
  bc_poor                BC's mean final success <= DDPGfD sparse's - 0.30
  one_demo_suffices      clip, DDPGfD sparse from 1 demonstration: mean final success >= 0.90

  claims.py is a module of aggregate.py; evaluate() and markdown() are its interface.
"""

MIN_SEEDS = 3
SOLVED, FAILED, SAME, BETTER, FASTER_RATIO, TIME_RATIO, BC_GAP, ONE_DEMO = 0.95, 0.10, 0.10, 0.10, 0.5, 0.8, 0.30, 0.90


def _seeds(block):
    return len(block["seeds_done"]) if block else 0


def _pct(v):
    return "-" if v is None else f"{100 * v:.0f}%"


def _censored_steps_to_90(block):
    """Mean env steps to 90% over the seeds, a seed that never got there counting its run's length."""
    steps = [s if s is not None else block["env_steps"].get(seed) for seed, s in block["steps_to_90"].items()]
    steps = [s for s in steps if s is not None]
    return sum(steps) / len(steps) if steps else None


def _solves(m):
    b = m.get("ddpgfd_sparse")
    per_seed = list(b["final_success"].values()) if b else []
    text = "final success " + (", ".join(_pct(v) for v in per_seed) or "-")
    return bool(per_seed) and all(v >= SOLVED for v in per_seed), text, [b]


def _ddpg_fails(m):
    b = m.get("ddpg_sparse")
    v = b["final_success_mean"] if b else None
    return v is not None and v <= FAILED, f"final success {_pct(v)}", [b]


def _sparse_matches_shaped(m):
    a, b = m.get("ddpgfd_sparse"), m.get("ddpgfd_shaped")
    va, vb = (a or {}).get("final_success_mean"), (b or {}).get("final_success_mean")
    ok = va is not None and vb is not None and abs(va - vb) <= SAME
    return ok, f"sparse {_pct(va)}, shaped {_pct(vb)}", [a, b]


def _ddpgfd_beats_ddpg(m):
    a, b = m.get("ddpgfd_shaped"), m.get("ddpg_shaped")
    va, vb = (a or {}).get("final_success_mean"), (b or {}).get("final_success_mean")
    ta = _censored_steps_to_90(a) if a else None
    tb = _censored_steps_to_90(b) if b else None
    text = f"DDPGfD {_pct(va)}, DDPG {_pct(vb)} final; to 90%: {'-' if ta is None else f'{ta:,.0f}'} vs " \
           f"{'-' if tb is None else f'{tb:,.0f}'} env steps"
    if va is None or vb is None:
        return False, text, [a, b]
    ok = va >= vb + BETTER or (abs(va - vb) <= BETTER and ta is not None and tb is not None and ta <= TIME_RATIO * tb)
    return ok, text, [a, b]


def _faster_than_demos(m):
    b = m.get("ddpgfd_sparse")
    r = (b or {}).get("steps_per_success_over_demos")
    sps = (b or {}).get("steps_per_success_mean")
    text = "-" if r is None else f"{sps:.1f} steps vs the demonstrations' {sps / r:.1f}: {1 / r:.1f}x faster"
    return r is not None and r <= FASTER_RATIO, text, [b]


def _bc_poor(m):
    a, b = m.get("bc"), m.get("ddpgfd_sparse")
    va, vb = (a or {}).get("final_success_mean"), (b or {}).get("final_success_mean")
    ok = va is not None and vb is not None and va <= vb - BC_GAP
    return ok, f"BC {_pct(va)}, DDPGfD sparse {_pct(vb)}", [a, b]


CLAIMS = [
    ("ddpgfd_sparse_solves", "DDPGfD with the sparse reward solves all four tasks", _solves),
    ("ddpg_sparse_fails", "DDPG with the sparse reward and no demonstrations fails", _ddpg_fails),
    ("sparse_matches_shaped", "DDPGfD sparse does about as well as DDPGfD shaped", _sparse_matches_shaped),
    ("ddpgfd_beats_ddpg", "DDPGfD beats DDPG even with the shaped reward", _ddpgfd_beats_ddpg),
    ("faster_than_demos", "Learned policies insert 2-4x faster than the demonstrations", _faster_than_demos),
    ("bc_poor", "Behaviour cloning (of the same demonstrations) does poorly", _bc_poor),
]
TASKS = ["peg", "drive", "clip", "cable"]


def _overall(per_task):
    verdicts = [t["verdict"] for t in per_task.values()]
    if all(t["seeds"] == 0 for t in per_task.values()):
        return "not measured"
    if "pending" in verdicts:
        return "incomplete"
    if all(v == "yes" for v in verdicts):
        return "reproduced"
    if all(v == "no" for v in verdicts):
        return "not reproduced"
    return "partly"


def evaluate(tasks_out, series):
    """[{"id", "claim", "status", "tasks": {task: {"verdict", "measured", "seeds"}}}]: every
    claim of CLAIMS on each of TASKS, then one_demo_suffices on clip from the demo-count series."""
    claims = []
    for cid, text, rule in CLAIMS:
        per_task = {}
        for task in TASKS:
            t = tasks_out.get(task)
            methods = t["methods"] if t else {}
            ok, measured, blocks = rule(methods)
            seeds = min(_seeds(b) for b in blocks)
            verdict = "pending" if seeds < MIN_SEEDS else ("yes" if ok else "no")
            per_task[task] = {"verdict": verdict, "measured": measured, "seeds": seeds}
        claims.append({"id": cid, "claim": text, "status": _overall(per_task), "tasks": per_task})
    one = next((e for e in (series or {}).get("series", []) if e["demos"] == 1), None)
    seeds = len(one["seeds_done"]) if one else 0
    v = one["final_success_mean"] if one else None
    verdict = "pending" if seeds < MIN_SEEDS else ("yes" if v >= ONE_DEMO else "no")
    per_task = {"clip": {"verdict": verdict, "measured": f"final success {_pct(v)} from 1 demonstration",
                         "seeds": seeds}}
    claims.append({"id": "one_demo_suffices", "claim": "One demonstration suffices on clip",
                   "status": _overall(per_task), "tasks": per_task})
    return claims


def markdown(claims):
    """The claims as a Markdown table: a row per claim, a column per task (verdict and number)."""
    lines = ["| claim | status | " + " | ".join(TASKS) + " |", "|---|---|" + "---|" * len(TASKS)]
    for c in claims:
        cells = []
        for task in TASKS:
            t = c["tasks"].get(task)
            if t is None:
                cells.append("")
            elif t["seeds"] == 0:
                cells.append("not run")
            else:
                seeds = "1 seed" if t["seeds"] == 1 else f"{t['seeds']} seeds"
                cells.append(f"{t['verdict']}: {t['measured']} ({seeds})")
        lines.append(f"| {c['claim']} | {c['status']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
