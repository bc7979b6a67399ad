#!/usr/bin/env bash
# The reservoir-selection screen (NOTE.md): 15 reservoir seeds x 3 data seeds
# of the default pipeline (`recna generalize --methods dagger`), each model
# run in E1, in ten E2-sized rooms of the training range (1500-1509, where a
# choice would be made) and in ten E2-sized validation rooms (2500-2509,
# where it is judged). About 12 minutes on two cores.
#
#     docs/results/validation/screens/reservoir-selection/run.sh OUT_DIR
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 OUT_DIR" >&2; exit 2; }
out=$1
cd "$(dirname "$0")/../../../../.."
cargo build --release -q -p recna-trainer
recna=target/release/recna
rooms=$(mktemp -d)
trap 'rm -rf "$rooms"' EXIT
arenas=assets/arenas/e1.json
for seed in $(seq 1500 1509) $(seq 2500 2509); do
  "$recna" arena --seed "$seed" --size 320x240 --out "$rooms/g$seed.json" >/dev/null
  arenas="$arenas,$rooms/g$seed.json"
done
"$recna" generalize --set validation --arenas 0 --reservoir-seeds 15 --data-seeds 3 \
  --eval-arenas "$arenas" --methods dagger --out "$out"
