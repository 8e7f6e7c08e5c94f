#!/usr/bin/env python3
"""Demonstration logs (msgs/demo_log.h) for bench/run paper, without the C++ build.

  demolog.py prefix SRC N DST   the first N demonstrations of SRC, byte for byte, into DST
  demolog.py stats LOG          one JSON object: count, mean_steps, mean_final_shaped,
                                mean_shaped_return, min/max final_shaped

A demonstration log is an LCM event log holding, per demonstration, an EPISODE_REPORT event
(ddpgfd_msgs.episode_report_t) followed by a TRANSITIONS event (the whole episode). An event,
big-endian: uint32 sync 0xEDA1DA01, int64 event number, int64 timestamp, int32 channel length,
int32 data length, the channel, the data (common/lcm_event_log.h).

Why a prefix and not `ddpgfd train --demos N`: a number there records N fresh scripted
demonstrations with the run's own --seed (tools/train/in_process_trainer.cc), so every seed of
a demo-count run would learn from other demonstrations, none of them those of the 100-demo runs.
The first N episodes of the one 100-demo log are the same demonstrations for every seed and
nested across N (the 1 is in the 2, ..., the 10 in the 100). `ddpgfd demos --count N --seed 7`
would give the same N (tools/demos/demo_recorder.cc: attempt k uses DeriveSeed(7,
"demonstrations", k) and keeps the successes in order; checked for peg, N = 5: the same
transitions), except that it stops with an error when N successes take more than 3N attempts,
where the 100-demo recording may go on to 300; the prefix has no such edge.
"""
import json
import os
import struct
import sys

SYNC = 0xEDA1DA01
HEADER = struct.Struct(">IqqII")  # sync, event number, timestamp, channel length, data length
REPORT = "EPISODE_REPORT"
TRANSITIONS = "TRANSITIONS"


def events(path):
    """Yields (offset, end, channel, data) of every event; raises ValueError on a damaged log."""
    with open(path, "rb") as f:
        blob = f.read()
    pos = 0
    while pos < len(blob):
        if pos + HEADER.size > len(blob):
            raise ValueError(f"{path}: truncated event header at byte {pos}")
        sync, _, _, chan_len, data_len = HEADER.unpack_from(blob, pos)
        if sync != SYNC:
            raise ValueError(f"{path}: no sync word at byte {pos} (not an LCM log?)")
        start = pos + HEADER.size
        end = start + chan_len + data_len
        if end > len(blob):
            raise ValueError(f"{path}: event at byte {pos} runs past the end of the file")
        channel = blob[start:start + chan_len].decode("ascii", "replace")
        yield pos, end, channel, blob[start + chan_len:end]
        pos = end


class _Reader:
    def __init__(self, data):
        self.data, self.pos = data, 8  # an LCM message starts with its 8-byte fingerprint

    def take(self, fmt):
        (v,) = struct.unpack_from(">" + fmt, self.data, self.pos)
        self.pos += struct.calcsize(">" + fmt)
        return v

    def string(self):
        n = self.take("i")  # length including the terminating NUL
        s = self.data[self.pos:self.pos + n - 1].decode("utf-8", "replace")
        self.pos += n
        return s


def decode_report(data):
    """ddpgfd_msgs.episode_report_t (lcmtypes/episode_report_t.lcm), field by field."""
    r = _Reader(data)
    report = {}
    for name, fmt in [("utime", "q"), ("seq", "q"), ("actor_id", "i"), ("episode_id", "q"), ("is_eval", "b")]:
        report[name] = r.take(fmt)
    report["task"] = r.string()
    report["reward"] = r.string()
    for name, fmt in [("policy_version", "q"), ("steps", "i"), ("sparse_return", "f"), ("shaped_return", "f"),
                      ("final_shaped", "f"), ("success", "b"), ("steps_to_success", "i"), ("wall_s", "f")]:
        report[name] = r.take(fmt)
    return report


def reports(path):
    return [decode_report(data) for _, _, channel, data in events(path) if channel == REPORT]


def stats(path):
    """The demonstrations' numbers. final_shaped is the shaped reward at a demonstration's last
    step; a recorded demonstration is a success and its episode ends at the goal, so this is the
    shaped reward at the moment of insertion -- what an evaluation episode that inserts records
    as its mean_shaped contribution (tools/train/train_outputs.cc Evaluate)."""
    rs = reports(path)
    if not rs:
        raise ValueError(f"{path}: no demonstrations")
    n = len(rs)
    finals = [r["final_shaped"] for r in rs]
    return {"log": os.path.basename(path), "task": rs[0]["task"], "count": n,
            "mean_steps": sum(r["steps"] for r in rs) / n,
            "mean_final_shaped": sum(finals) / n, "min_final_shaped": min(finals), "max_final_shaped": max(finals),
            "mean_shaped_return": sum(r["shaped_return"] for r in rs) / n,
            "success": sum(1 for r in rs if r["success"]) / n}


def prefix(src, n, dst):
    """Copies the events of SRC up to and including the N-th TRANSITIONS event into DST
    (written to DST.tmp and renamed, as the C++ writer does)."""
    with open(src, "rb") as f:
        blob = f.read()
    done, cut = 0, None
    for _, end, channel, _ in events(src):
        if channel == TRANSITIONS:
            done += 1
            if done == n:
                cut = end
                break
    if cut is None:
        raise ValueError(f"{src}: holds {done} demonstrations, fewer than {n}")
    tmp = dst + ".tmp"
    with open(tmp, "wb") as f:
        f.write(blob[:cut])
    os.replace(tmp, dst)


def main(argv):
    if len(argv) == 4 and argv[0] == "prefix" and argv[2].isdigit() and int(argv[2]) > 0:
        prefix(argv[1], int(argv[2]), argv[3])
    elif len(argv) == 2 and argv[0] == "stats":
        print(json.dumps(stats(argv[1])))
    else:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except (OSError, ValueError) as e:
        print(f"demolog: {e}", file=sys.stderr)
        sys.exit(1)
