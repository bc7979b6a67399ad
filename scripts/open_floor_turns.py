#!/usr/bin/env python3
"""How a controller turns in open floor: in `recna eval` runs (their
`trajectory.csv`), the rows where no obstacle edge is within `--clear` d.u.
of the robot and no present target is in any sensor ray's line (traced as
`scripts/target_in_view.py` does), and the turn there (degrees a step,
positive to the left). A constant turn there is a loop of radius
speed / turn (in radians); RECNA's TS runs in E2 hold one (README, "Rooms the
size of E2").

    python3 scripts/open_floor_turns.py --arena-dir ROOMS RUN_DIR...

Each RUN_DIR's `summary.json` names its arena; ROOMS holds the arena files
as `<name>.json` (the arena's `name` field). Prints one line a run and the
mean over the runs of each label (a RUN_DIR's parent folder's name).
"""
import argparse
import csv
import json
import math
import os
import statistics as st
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from target_in_view import first_target, segments  # noqa: E402


def clearance(x, y, walls):
    """Distance from (x, y) to the nearest obstacle edge."""
    best = math.inf
    for (ax, ay), (bx, by) in walls:
        ex, ey = bx - ax, by - ay
        t = max(0.0, min(1.0, ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)))
        best = min(best, math.hypot(x - ax - t * ex, y - ay - t * ey))
    return best


def open_floor_turns(run, arenas, clear, every):
    summary = json.load(open(os.path.join(run, "summary.json")))
    arena = arenas[summary["arena"]]
    walls = segments(arena)
    targets = [(t["disc"]["center"], t["disc"]["radius"]) for t in arena["targets"]]
    present = [True] * len(targets)
    turns = []
    with open(os.path.join(run, "trajectory.csv")) as f:
        for i, row in enumerate(csv.DictReader(f)):
            x, y, h = float(row["x"]), float(row["y"]), math.radians(float(row["heading"]))
            if i % every == 0 and clearance(x, y, walls) >= clear:
                rays = (h + math.radians(-90 + 11.25 * s) for s in range(17))
                if all(first_target(x, y, math.cos(b), math.sin(b), walls, targets, present)[0] is None for b in rays):
                    turns.append(float(row["turn"]))
            if row["captured"] == "1":
                # The captured target (the nearest) is absent until the other
                # is captured (`src/world.rs`).
                k = min(range(len(targets)), key=lambda k: math.dist(targets[k][0], (x, y)))
                present = [j != k for j in range(len(targets))]
    return summary["arena"], turns


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arena-dir", required=True)
    ap.add_argument("--clear", type=float, default=60.0, help="least distance to any obstacle edge, d.u.")
    ap.add_argument("--every", type=int, default=5, help="sample every this many rows")
    ap.add_argument("runs", nargs="+")
    a = ap.parse_args()
    arenas = {}
    for name in os.listdir(a.arena_dir):
        if name.endswith(".json"):
            ar = json.load(open(os.path.join(a.arena_dir, name)))
            arenas[ar["name"]] = ar
    by_label = {}
    for run in a.runs:
        arena, turns = open_floor_turns(run, arenas, a.clear, a.every)
        label = os.path.basename(os.path.dirname(os.path.abspath(run)))
        if turns:
            m, sd = st.mean(turns), st.pstdev(turns)
            print(f"{run}: {arena}, {len(turns)} open-floor rows, turn {m:+.2f} sd {sd:.2f}")
            by_label.setdefault(label, []).append((m, len(turns)))
        else:
            print(f"{run}: {arena}, no open-floor rows")
    for label, ms in sorted(by_label.items()):
        means = [m for m, _ in ms]
        absm = [abs(m) for m in means]
        print(f"{label}: {len(ms)} runs with open floor, mean turn {st.mean(means):+.2f} "
              f"(|mean| {st.mean(absm):.2f}, runs' means {min(means):+.2f} to {max(means):+.2f}), "
              f"{sum(n for _, n in ms)} rows")


if __name__ == "__main__":
    main()
