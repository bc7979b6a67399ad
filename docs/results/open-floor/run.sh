#!/usr/bin/env bash
# The open-floor look (README.md here): 9 default-pipeline models (data seeds
# 1-3 x reservoir seeds 1-3, `recna fit`), each driving EE alone and TS alone
# for 5,000 steps (`recna eval --behavior`) from the start of five E2-sized
# validation rooms (`recna arena --seed 2500..2504 --size 320x240`), the
# teacher pairs of seeds 1-3 likewise (`recna eval --teacher`), then
# `scripts/open_floor_turns.py`. About 6 minutes on two cores.
# With `patches/mirror.patch` of ../validation/screens/large-rooms applied and
# RECNA_MIRROR=1, VARIANT=mirror fits the mirrored models instead.
#
#     docs/results/open-floor/run.sh OUT_DIR [VARIANT]
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 OUT_DIR [VARIANT]" >&2; exit 2; }
out=$1
v=${2:-default}
cd "$(dirname "$0")/../../.."
cargo build --release -q -p recna-trainer
recna=target/release/recna
mkdir -p "$out/rooms" "$out/models" "$out/runs"
for s in 2500 2501 2502 2503 2504; do
  "$recna" arena --seed $s --size 320x240 --out "$out/rooms/g$s.json" >/dev/null
done
for d in 1 2 3; do for r in 1 2 3; do
  "$recna" fit --arena assets/arenas/e1.json --reservoir 600 --seed $r --data-seed $d \
    --out "$out/models/$v-d$d-r$r.json" >/dev/null
done; done
for b in ee ts; do
  for m in "$out"/models/$v-d*-r*.json; do for s in 2500 2501 2502 2503 2504; do
    "$recna" eval --model "$m" --arena "$out/rooms/g$s.json" --behavior $b --steps 5000 --seed 1 \
      --out "$out/runs/$v-$b/$(basename "$m" .json)-g$s" >/dev/null
  done; done
  if [ "$v" = default ]; then
    for d in 1 2 3; do for s in 2500 2501 2502 2503 2504; do
      "$recna" eval --teacher --arena "$out/rooms/g$s.json" --behavior $b --steps 5000 --seed $d \
        --out "$out/runs/teachers-$b/d$d-g$s" >/dev/null
    done; done
  fi
done
python3 scripts/open_floor_turns.py --arena-dir "$out/rooms" "$out"/runs/*/*
