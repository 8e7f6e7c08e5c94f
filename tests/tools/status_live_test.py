#!/usr/bin/env python3
"""`ddpgfd status` against a running stack, in this network namespace.

A `ddpgfd train --distributed` stack (slot, two actors, an evaluator) runs;
then:
- `ddpgfd status --once --json` lists the replay server, the learner, both
  actors and the evaluator, each with this host's name and a pid that is the
  real process (its /proc cmdline names the program), the learner updating,
  the replay holding items, the actors on a weights version >= 0;
- the live view in a pseudo-terminal (as a person sees it) redraws in place
  (clear-screen sequence) with a row per process; one actor
  stopped (SIGSTOP: it sends nothing, the launcher keeps the run going for
  --actor-silence-s) shows as SILENT within a few seconds while the others
  stay live, and live again after SIGCONT; SIGINT ends the view with exit 0;
- with nothing on the buses, `--once` says so and exits 1.

  tests/tools/status_live_test.py BUILD_DIR   (run under tests/support/netns_run)
"""
import json
import os
import pty
import select
import signal
import socket
import subprocess
import sys
import tempfile
import time

build = sys.argv[1]
ddpgfd = os.path.join(build, "tools", "ddpgfd")
failures = []


def check(condition, what):
    if not condition:
        failures.append(what)
        print("FAIL:", what, flush=True)


def status_json(listen_s=3):
    out = subprocess.run([ddpgfd, "status", "--once", "--json", "--listen-s", str(listen_s), "--no-robot"],
                         capture_output=True, text=True, timeout=60)
    return out.returncode, (json.loads(out.stdout) if out.stdout.strip().startswith("{") else None), out


def cmdline(pid):
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode()
    except OSError:
        return ""


# Nothing running yet: --once says so, exit 1.
quiet = subprocess.run([ddpgfd, "status", "--once", "--listen-s", "1.5"], capture_output=True, text=True, timeout=30)
check(quiet.returncode == 1, f"--once with nothing on the buses exits 1 (got {quiet.returncode})")
check("no ddpgfd process heard" in quiet.stdout, f"--once says nothing was heard: {quiet.stdout!r}")
bad = subprocess.run([ddpgfd, "status", "--json"], capture_output=True, text=True, timeout=30)
check(bad.returncode == 2 and "--json: only with --once" in bad.stderr + bad.stdout,
      f"--json without --once: exit 2 naming it (got {bad.returncode}: {bad.stderr!r})")

work = tempfile.mkdtemp(prefix="ddpgfd-status-")
train = subprocess.Popen([ddpgfd, "train", "--distributed", "--task", "slot", "--actors", "2", "--env-steps",
                          "1000000", "--log-level", "warn", "--out", os.path.join(work, "run")],
                         stdout=open(os.path.join(work, "train.log"), "w"), stderr=subprocess.STDOUT)
try:
    # The stack is up once every process has sent telemetry and the actors act on learned weights.
    view = None
    deadline = time.time() + 120
    while time.time() < deadline:
        code, view, _ = status_json(2)
        if view:
            roles = sorted(p["role"] for p in view["processes"] if not p["silent"])
            actors = [p for p in view["processes"] if p["role"] == "actor"]
            learner = [p for p in view["processes"] if p["role"] == "learner"]
            if (roles == ["actor", "actor", "evaluator", "learner", "replay"] and
                    all((p["weights_version"] or -1) >= 0 for p in actors) and
                    learner and (learner[0]["updates_per_s"] or 0) > 0):
                break
        time.sleep(1)
    check(view is not None, "status --once --json printed JSON")
    procs = view["processes"] if view else []
    roles = sorted(p["role"] for p in procs)
    check(roles == ["actor", "actor", "evaluator", "learner", "replay"], f"one row per process: {roles}")
    programs = {"replay": "ddpgfd-replay", "learner": "ddpgfd-learner", "actor": "ddpgfd-actor",
                "evaluator": "ddpgfd-actor"}
    host = socket.gethostname()
    for p in procs:
        check(p["host"] == host, f"{p['role']} host {p['host']!r} is {host!r}")
        check(programs[p["role"]] in cmdline(p["pid"]), f"{p['role']} pid {p['pid']} is {programs[p['role']]}")
        check(p["uptime_s"] is not None and 0 < p["uptime_s"] < 300, f"{p['role']} uptime {p['uptime_s']}")
    learner = [p for p in procs if p["role"] == "learner"]
    replay = [p for p in procs if p["role"] == "replay"]
    actors = sorted((p for p in procs if p["role"] == "actor"), key=lambda p: p["id"])
    check(learner and learner[0]["updates_per_s"] and learner[0]["updates_per_s"] > 0, f"learner updating: {learner}")
    check(replay and replay[0]["replay_size"] and replay[0]["replay_size"] > 0, f"replay holds items: {replay}")
    check(len(actors) == 2 and [a["id"] for a in actors] == [0, 1], f"actors 0 and 1: {actors}")
    check(all(a["weights_version"] is not None and a["weights_version"] >= 0 for a in actors),
          f"actors on learned weights: {actors}")
    check(all(a["env_steps_per_s"] is not None and a["env_steps_per_s"] > 0 for a in actors),
          f"actors stepping: {actors}")

    # The live view in a pseudo-terminal.
    pid, fd = pty.fork()
    if pid == 0:
        os.execv(ddpgfd, [ddpgfd, "status", "--refresh-s", "0.5", "--silence-s", "2", "--no-robot"])
    screen = b""
    CLEAR = b"\x1b[H\x1b[2J"

    def read_for(seconds):
        global screen
        end = time.time() + seconds
        while time.time() < end:
            ready, _, _ = select.select([fd], [], [], 0.2)
            if ready:
                try:
                    screen += os.read(fd, 65536)
                except OSError:
                    return

    def last_complete_frame():
        # The frame after the last clear-screen may still be arriving when read_for stops (CI once saw
        # its header and two of five rows), so read the last frame that another redraw followed.
        frames = screen.split(CLEAR)
        return frames[-2].decode(errors="replace") if len(frames) >= 3 else ""

    read_for(4)
    frames = screen.split(CLEAR)
    check(len(frames) >= 4, f"the view redraws in place on a terminal ({len(frames) - 1} redraws in 4 s)")
    last = last_complete_frame()
    check("ddpgfd status: 5 processes, 0 silent" in last, f"live view header: {last[:200]!r}")
    check(last.count("\nactor ") == 2 and "\nevaluator " in last and "\nlearner " in last and "\nreplay " in last,
          f"live view rows: {last!r}")
    victim = actors[1]["pid"] if len(actors) == 2 else None
    if victim:
        os.kill(victim, signal.SIGSTOP)
        screen = b""
        read_for(4.5)
        last = last_complete_frame()
        row = [line for line in last.splitlines() if line.startswith("actor ") and f" {victim} " in line]
        check(row and "SILENT" in row[0], f"the stopped actor's row says SILENT: {row} in {last!r}")
        others = [line for line in last.splitlines() if line.startswith(("actor ", "learner ", "replay "))
                  and f" {victim} " not in line]
        check(len(others) == 3 and not any("SILENT" in line for line in others), f"the others stay live: {others}")
        check("1 silent" in last, f"header counts one silent: {last[:120]!r}")
        os.kill(victim, signal.SIGCONT)
        screen = b""
        read_for(3)
        last = last_complete_frame()
        check("5 processes, 0 silent" in last, f"live again after SIGCONT: {last[:120]!r}")
    os.kill(pid, signal.SIGINT)
    _, status = os.waitpid(pid, 0)
    check(os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, f"SIGINT ends the live view with exit 0 ({status})")
finally:
    train.send_signal(signal.SIGTERM)
    try:
        train.wait(60)
    except subprocess.TimeoutExpired:
        train.kill()
    if failures:
        print(open(os.path.join(work, "train.log")).read()[-3000:])
    subprocess.run(["rm", "-rf", work])

if failures:
    print(f"status_live_test: {len(failures)} failure(s)")
    sys.exit(1)
print("status_live_test: OK")
