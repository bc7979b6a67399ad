#!/usr/bin/env bash
# Rebuilds the shipped pretrained models: the seed-1 models (100, 200, 400 and
# 600 units, trained on E1 teacher data of seed 1) of one `recna reproduce`
# run, which also refreshes docs/results/. Re-bless the screenshot goldens
# afterwards (UPDATE_SNAPSHOTS=1), looking at each.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo run --release -q -p recna-trainer -- reproduce --out docs/results
for n in 100 200 400 600; do
  cp "docs/results/model-$n.json" "assets/models/recna-$n.json"
done
echo "wrote assets/models/recna-{100,200,400,600}.json"
