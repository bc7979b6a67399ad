#!/usr/bin/env bash
# From the pose of the last switch (step 15,000) of six E2 runs of the default
# pipeline (`recna eval --seed 1`; the hashes of ../summaries.txt), with only
# the target then present: TS alone for 5,000 steps, RECNA from a fresh state
# (noise seeds 1-3) and the teacher pairs of seeds 1-3 (README.md here). Under a minute.
#
#     docs/results/e2-in-view/from-the-switch/run.sh OUT_DIR MODELS_DIR
set -euo pipefail
[ $# -eq 2 ] || { echo "usage: $0 OUT_DIR MODELS_DIR" >&2; exit 2; }
# MODELS_DIR holds default-dD-rR.json, from `recna fit --arena assets/arenas/e1.json
# --reservoir 600 --seed R --data-seed D --out MODELS_DIR/default-dD-rR.json`.
out=$(realpath -m "$1"); models=$(realpath "$2")
cd "$(dirname "$0")/../../../.."
cargo build --release -q -p recna-trainer
recna=target/release/recna
mkdir -p $out
for dr in d1-r1 d1-r2 d1-r3 d2-r1 d2-r3 d3-r1; do
  $recna eval --model $models/default-$dr.json --arena assets/arenas/e2.json --seed 1 --out $out/ev-$dr > /dev/null
  python3 - $out/ev-$dr $out/e2-from-$dr.json <<'PY'
import csv, json, math, sys
run, dst = sys.argv[1], sys.argv[2]
arena = json.load(open("assets/arenas/e2.json"))
targets = [t["disc"]["center"] for t in arena["targets"]]
present = [True] * len(targets)
for i, row in enumerate(csv.DictReader(open(f"{run}/trajectory.csv"))):
    if i == 15000:
        x, y, h = float(row["x"]), float(row["y"]), float(row["heading"])
        break
    if row["captured"] == "1":
        px, py = float(row["x"]), float(row["y"])
        k = min(range(len(targets)), key=lambda k: math.dist(targets[k], (px, py)))
        present = [j != k for j in range(len(targets))]
arena["name"] = "E2 from " + run.rsplit("/", 1)[-1] + "'s last switch"
arena["start"] = {"x": x, "y": y, "heading_deg": h}
arena["targets"] = [t for t, p in zip(arena["targets"], present) if p]
json.dump(arena, open(dst, "w"), indent=1)
print(f"{run}: pose at step 15000 ({x:.1f}, {y:.1f}, {h:.1f} deg), targets present {present}")
PY
  for s in 1 2 3; do
    $recna eval --model $models/default-$dr.json --arena $out/e2-from-$dr.json --behavior ts --steps 5000 --seed $s --out $out/recna-$dr-s$s > /dev/null
    $recna eval --teacher --arena $out/e2-from-$dr.json --behavior ts --steps 5000 --seed $s --out $out/teacher-$dr-s$s > /dev/null
  done
done
# The table of README.md: each run's first capture step ("none": not in 5,000).
for dr in d1-r1 d1-r2 d1-r3 d2-r1 d2-r3 d3-r1; do
  python3 - "$out" $dr <<'PY'
import csv, json, sys
out, dr = sys.argv[1], sys.argv[2]
ev = json.load(open(f"{out}/ev-{dr}/summary.json"))
arena = json.load(open(f"{out}/e2-from-{dr}.json"))
def first(run):
    for i, row in enumerate(csv.DictReader(open(f"{out}/{run}/trajectory.csv"))):
        if row["captured"] == "1":
            return f"{i:,}"
    return "none"
st, tg = arena["start"], arena["targets"][0]["disc"]["center"]
recna = ", ".join(first(f"recna-{dr}-s{s}") for s in (1, 2, 3))
teachers = ", ".join(first(f"teacher-{dr}-s{s}") for s in (1, 2, 3))
phases = " / ".join(str(p["captures"]) for p in ev["phases"])
print(f"| {dr} | `{ev['trajectory_hash']}` | {phases} | ({st['x']:.0f}, {st['y']:.0f}), {st['heading_deg']:.0f}° "
      f"| ({tg[0]:.0f}, {tg[1]:.0f}) | {recna} | {teachers} |")
PY
done
