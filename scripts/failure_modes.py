#!/usr/bin/env python3
"""Why runs fail: counts the failure classes in a `recna generalize` (or
`recna reproduce`) runs.json, per method, over the generated arenas (or the
arenas named with --arena).

A run is correct when no phase is stuck, no EE phase captures a target and
every TS phase captures one (`src/protocol.rs`). A failed run is counted once
under each class one of its phases shows: `stuck` (a 1,000-step window of
moving steps inside a 10 d.u. box), `ee-touch` (an EE phase that captured),
`ts-miss` (a TS phase without a capture). With --phases, the TS misses are
also split by phase: the first TS phase (both targets present) and the second
(by then usually only the target RECNA did not capture last is present).

    python3 scripts/failure_modes.py docs/results/methods/runs.json
    python3 scripts/failure_modes.py docs/results/methods/runs.json --arena E2
"""
import argparse
import collections
import json


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", help="a runs.json")
    ap.add_argument("--arena", help="only this arena (default: the generated ones)")
    ap.add_argument("--phases", action="store_true", help="also count TS misses by phase")
    a = ap.parse_args()
    data = json.load(open(a.runs))
    runs = data["runs"] if isinstance(data, dict) else data
    by = collections.OrderedDict()
    for r in runs:
        s = r["summary"]
        generated = s["arena"] not in ("E1", "E2", "E3-pillars")
        if (a.arena and s["arena"] != a.arena) or (not a.arena and not generated):
            continue
        c = by.setdefault(r.get("method", "recna"), collections.Counter())
        c["runs"] += 1
        if s["correct"]:
            c["correct"] += 1
            continue
        classes = set()
        ts_seen = 0
        for p in s["phases"]:
            if p["behavior"] == "ts":
                ts_seen += 1
            if p["stuck"]:
                classes.add("stuck")
            elif p["behavior"] == "ee" and p["captures"] > 0:
                classes.add("ee-touch")
            elif p["behavior"] == "ts" and p["captures"] == 0:
                classes.add("ts-miss")
                classes.add(f"ts-miss-{ts_seen}")
        for k in classes:
            c[k] += 1
    extra = " first TS phase | second TS phase |" if a.phases else ""
    print(f"| method | runs | correct | failed: stuck | EE touch | TS miss |{extra}")
    print("|---|---:|---:|---:|---:|---:|" + ("---:|---:|" if a.phases else ""))
    for m, c in by.items():
        n = c["runs"]
        pct = lambda k: f"{100 * c[k] / n:.0f} %"
        row = f"| {m} | {n} | {pct('correct')} | {pct('stuck')} | {pct('ee-touch')} | {pct('ts-miss')} |"
        if a.phases:
            row += f" {pct('ts-miss-1')} | {pct('ts-miss-2')} |"
        print(row)


if __name__ == "__main__":
    main()
