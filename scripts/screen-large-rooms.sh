#!/usr/bin/env bash
# A validation screen in rooms the size of E2: 10 arenas generated at
# 320 x 240 d.u. (`recna arena --seed S --size 320x240`, validation seeds
# 2500-2509, disjoint from the validation set's 2000-2019 and the test set's
# 3000-), plus E1, 3 data seeds x 3 reservoir seeds of the default pipeline
# (`--methods dagger`) and whatever flags follow, then the failure classes.
# The generated validation and test rooms are 240 x 180; E2 is 320 x 240, and
# its misses (a whole second TS phase without a capture) show here too.
#
#
# ROOMS (first and last seed) and ROOM_FLAGS (`recna arena` flags) choose other
# rooms: the corner-target screens use seeds 2600-2609, also validation seeds,
# with the targets at least 0.8 of the diagonal apart as E2's are (0.82).
#
#     scripts/screen-large-rooms.sh OUT_DIR [recna generalize flags...]
#     scripts/screen-large-rooms.sh /tmp/large-default
#     scripts/screen-large-rooms.sh /tmp/large-gain-2 --output-gain 2
#     ROOMS="2600 2609" ROOM_FLAGS="--size 320x240 --target-separation 0.8" \
#       scripts/screen-large-rooms.sh /tmp/corner-default
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 OUT_DIR [recna generalize flags...]" >&2; exit 2; }
out=$1
shift
cd "$(dirname "$0")/.."
cargo build --release -q -p recna-trainer
recna=target/release/recna
rooms=$(mktemp -d)
trap 'rm -rf "$rooms"' EXIT
arenas=assets/arenas/e1.json
read -r first last <<<"${ROOMS:-2500 2509}"
# shellcheck disable=SC2086 # ROOM_FLAGS is a list of flags
for seed in $(seq "$first" "$last"); do
  "$recna" arena --seed "$seed" ${ROOM_FLAGS:---size 320x240} --out "$rooms/v$seed.json" >/dev/null
  arenas="$arenas,$rooms/v$seed.json"
done
"$recna" generalize --set validation --arenas 0 --reservoir-seeds 3 --data-seeds 3 \
  --eval-arenas "$arenas" --methods dagger "$@" --out "$out"
python3 scripts/failure_modes.py "$out/runs.json" --phases
