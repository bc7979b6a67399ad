#!/usr/bin/env python3
"""Whether a present target was in any sensor ray's line, phase by phase, in
`recna eval` runs (their `trajectory.csv`): a look at why a TS phase missed.

The 17 rays of `src/robot.rs` (bearings -90 to +90 degrees in 11.25 degree
steps, 300 d.u.) are traced from each row's pose through the arena's
obstacles (boxes and polygons occlude) to its targets; a captured target is
absent until the other is captured (`src/world.rs`). Rows are sampled every
`--every` steps. Per phase it prints the share of sampled rows with a
present target first in some ray, the nearest such target, and the mean turn
(degrees a step; positive is to the left: a loop held counter-clockwise).

    python3 scripts/target_in_view.py assets/arenas/e2.json RUN_DIR...
"""
import argparse
import csv
import json
import math


def segments(arena):
    out = []
    for o in arena["obstacles"]:
        if "polygon" in o:
            pts = o["polygon"]
        else:
            (a, b), (c, d) = o["box"]["min"], o["box"]["max"]
            pts = [(a, b), (c, b), (c, d), (a, d)]
        out += [(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
    return out


def first_target(x, y, dx, dy, walls, targets, present, reach=300.0):
    """The index of the target a ray hits first (before any wall), or None,
    and its distance."""
    best, hit = reach, None
    for p, q in walls:
        ex, ey = q[0] - p[0], q[1] - p[1]
        den = dx * ey - dy * ex
        if abs(den) < 1e-12:
            continue
        t = ((p[0] - x) * ey - (p[1] - y) * ex) / den
        u = ((p[0] - x) * dy - (p[1] - y) * dx) / den
        if t > 0 and 0 <= u <= 1 and t < best:
            best, hit = t, None
    for k, (c, r) in enumerate(targets):
        if not present[k]:
            continue
        fx, fy = x - c[0], y - c[1]
        b = fx * dx + fy * dy
        disc = b * b - (fx * fx + fy * fy - r * r)
        if disc >= 0:
            t = -b - math.sqrt(disc)
            if 0 < t < best:
                best, hit = t, k
    return hit, best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("arena", help="the arena JSON the runs drove in")
    ap.add_argument("runs", nargs="+", help="`recna eval --out` folders")
    ap.add_argument("--every", type=int, default=4, help="sample every N-th row (default 4)")
    ap.add_argument("--phases", type=int, default=4, help="phases of the protocol (default 4)")
    a = ap.parse_args()
    arena = json.load(open(a.arena))
    walls = segments(arena)
    targets = [(t["disc"]["center"], t["disc"]["radius"]) for t in arena["targets"]]
    bearings = [math.radians(-90 + 11.25 * i) for i in range(17)]
    for run in a.runs:
        rows = list(csv.DictReader(open(f"{run}/trajectory.csv")))
        present, before = [True] * len(targets), []
        for row in rows:
            before.append(tuple(present))
            if row["captured"] == "1":
                x, y = float(row["x"]), float(row["y"])
                k = min(range(len(targets)), key=lambda k: math.dist(targets[k][0], (x, y)))
                present = [True] * len(targets)
                present[k] = False
        n = len(rows) // a.phases
        cells = []
        for ph in range(a.phases):
            sampled = seen = 0
            nearest, turn = math.inf, 0.0
            for i in range(ph * n, (ph + 1) * n):
                turn += float(rows[i]["turn"])
                if i % a.every:
                    continue
                row = rows[i]
                x, y, h = float(row["x"]), float(row["y"]), math.radians(float(row["heading"]))
                sampled += 1
                hits = [first_target(x, y, math.cos(h + b), math.sin(h + b), walls, targets, before[i]) for b in bearings]
                dists = [d for k, d in hits if k is not None]
                if dists:
                    seen += 1
                    nearest = min(nearest, min(dists))
            near = "-" if nearest == math.inf else f"{nearest:.0f}"
            cells.append(f"phase {ph + 1}: {100 * seen / max(sampled, 1):4.1f} % in view, nearest {near:>3}, turn {turn / n:+.2f}")
        print(f"{run}: " + " | ".join(cells))


if __name__ == "__main__":
    main()
