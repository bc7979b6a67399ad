#!/usr/bin/env python3
"""Compares two `recna generalize` runs.json files run by run: the shares
correct, strict and stuck, collisions a run, and for correct and strict the
runs gained and lost and the sign test's z = (gained - lost) / sqrt(gained +
lost). Runs are paired by method, data seed, reservoir seed and arena (the
README's "paired z"); only runs present in both files count.

    python3 scripts/paired_runs.py BASE/runs.json NEW/runs.json            # generated arenas
    python3 scripts/paired_runs.py BASE/runs.json NEW/runs.json --arena E1
    python3 scripts/paired_runs.py BASE/runs.json NEW/runs.json --arena all
"""
import argparse
import json
import math


def load(path):
    data = json.load(open(path))
    runs = data["runs"] if isinstance(data, dict) else data
    return {(r.get("method"), r["data_seed"], r["reservoir_seed"], r["summary"]["arena"]): r["summary"] for r in runs}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", help="the runs.json compared against")
    ap.add_argument("new", help="the runs.json compared")
    ap.add_argument("--arena", default="gen", help="gen (the generated arenas, default), all, or an arena's name")
    a = ap.parse_args()
    base, new = load(a.base), load(a.new)

    def chosen(key):
        arena = key[3]
        return arena.startswith("gen") if a.arena == "gen" else a.arena == "all" or arena == a.arena

    keys = [k for k in base if k in new and chosen(k)]
    if not keys:
        raise SystemExit(f"no run of arena `{a.arena}` in both files")
    n = len(keys)

    def shares(d):
        correct = sum(d[k]["correct"] for k in keys)
        strict = sum(d[k]["strict"] for k in keys)
        stuck = sum(any(p["stuck"] for p in d[k]["phases"]) for k in keys)
        collisions = sum(d[k]["collisions"] for k in keys) / n
        return (f"correct {100 * correct / n:.0f} %, strict {100 * strict / n:.0f} %, "
                f"stuck {100 * stuck / n:.0f} %, {collisions:.2f} collisions a run")

    print(f"{a.arena}: {n} runs in both")
    print(f"  base: {shares(base)}")
    print(f"  new:  {shares(new)}")
    for column in ("correct", "strict"):
        gained = sum(1 for k in keys if new[k][column] and not base[k][column])
        lost = sum(1 for k in keys if base[k][column] and not new[k][column])
        z = (gained - lost) / math.sqrt(gained + lost) if gained + lost else 0.0
        print(f"  {column}: {gained} gained, {lost} lost, z = {z:.1f}")


if __name__ == "__main__":
    main()
