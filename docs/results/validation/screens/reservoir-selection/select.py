#!/usr/bin/env python3
"""Would choosing the reservoir on E2-sized training-range rooms help?

Reads runs.csv (45 default-pipeline models: data seeds 1-3 x reservoir
seeds 1-15, each run in E1, in rooms 1500-1509 and in rooms 2500-2509, all
320 x 240). For each data seed and each pool of K reservoir seeds
(g, g + P, g + 2P, ... for P = 15 / K pools), the model with the most
strict-correct runs in rooms 1500-1509 (ties: the most correct, then the
first) is "chosen"; it is then judged in rooms 2500-2509, against the
pool's first model (no choice) and the pool's mean. Also: the correlation
over the 45 models between the two sets of rooms, and whether models differ
more than chance would make them (each room's success rate over the models
taken as the chance of success of any model in that room).

    python3 select.py [K]
"""
import collections
import csv
import statistics as st
import sys
from pathlib import Path

K = int(sys.argv[1]) if len(sys.argv) > 1 else 5
rows = list(csv.DictReader(open(Path(__file__).with_name("runs.csv"))))
model = collections.defaultdict(dict)
for r in rows:
    model[(int(r["data_seed"]), int(r["reservoir_seed"]))][r["arena"]] = (int(r["strict"]), int(r["correct"]))


def score(m, prefix):
    runs = [v for a, v in model[m].items() if a.startswith(prefix)]
    return sum(s for s, _ in runs), sum(c for _, c in runs), len(runs)


choose = {m: score(m, "gen-15") for m in model}
judge = {m: score(m, "gen-25") for m in model}
seeds = sorted({r for _, r in model})
pools = len(seeds) // K
print(f"{len(model)} models, pools of K = {K} reservoir seeds ({pools} a data seed)")
ms = sorted(model)
for i, what in [(1, "correct"), (0, "strict")]:
    rho = st.correlation([choose[m][i] for m in ms], [judge[m][i] for m in ms])
    print(f"correlation over the models, rooms 1500-1509 against 2500-2509, {what} runs: {rho:+.2f}")
tot = collections.Counter()
for d in sorted({d for d, _ in model}):
    for g in range(1, pools + 1):
        pool = [(d, g + pools * j) for j in range(K)]
        best = max(pool, key=lambda m: choose[m][:2])  # the first of equals
        for name, ms_ in [("chosen", [best]), ("first", [pool[0]])]:
            tot[name, 0] += judge[ms_[0]][0]
            tot[name, 1] += judge[ms_[0]][1]
        tot["mean", 0] += sum(judge[m][0] for m in pool) / K
        tot["mean", 1] += sum(judge[m][1] for m in pool) / K
        tot["runs"] += judge[best][2]
        tot["e1 strict"] += model[best]["E1"][0]
        tot["e1 correct"] += model[best]["E1"][1]
        tot["pools"] += 1
n = tot["runs"]
for name in ["chosen", "first", "mean"]:
    print(f"rooms 2500-2509, {name:>6}: {tot[name, 1] / n:.0%} correct, {tot[name, 0] / n:.0%} strict ({n} runs)")
print(f"E1, the chosen models: {tot['e1 correct']}/{tot['pools']} correct, {tot['e1 strict']}/{tot['pools']} strict")
# Do the models differ by more than chance? Per-model correct counts in the
# judging rooms against the binomial spread with each room's own rate.
rooms = sorted({a for m in model for a in model[m] if a.startswith("gen-25")})
rate = {a: st.mean(model[m][a][1] for m in ms) for a in rooms}
counts = [sum(model[m][a][1] for a in rooms) for m in ms]
chance = sum(p * (1 - p) for p in rate.values())
print(f"per-model correct runs in rooms 2500-2509: variance {st.pvariance(counts):.2f}, "
      f"chance alone {chance:.2f} (mean {st.mean(counts):.2f} of {len(rooms)})")
