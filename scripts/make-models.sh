#!/usr/bin/env bash
# Rebuilds the shipped pretrained models and the committed results:
# - docs/results/: one `recna reproduce` run (Table III, E1 demonstrations,
#   the paper's protocol, ablations, figures); its seed-1 models (100, 200,
#   400 and 600 units) become assets/models/recna-{100,200,400,600}.json;
# - docs/results/extension/: RECNA's generalization extension (demonstrations
#   in E1 and E3, 600 units, evaluated in E1 and E2); its seed-1 model becomes
#   assets/models/recna-600-e1e3.json;
# - assets/models/recna-600-dagger.json: the default pipeline (`recna fit`:
#   the best of 5 teacher pairs records E1 demonstrations, then 5 DAgger
#   rounds of 10 start poses each; targets read at 4, distances read as
#   exp(-d / 0.02); the readout × 1.5 with a contact input after 2 blocked
#   steps, the side the streak began with), 600 units,
#   seed 1.
# Re-bless the screenshot goldens afterwards (UPDATE_SNAPSHOTS=1), looking at
# each.
set -euo pipefail
cd "$(dirname "$0")/.."
recna() { cargo run --release -q -p recna-trainer -- "$@"; }
recna reproduce --out docs/results
for n in 100 200 400 600; do
  cp "docs/results/model-$n.json" "assets/models/recna-$n.json"
done
recna reproduce --out docs/results/extension --sizes 600 \
  --extra-demo-arenas assets/arenas/e3.json --general-arenas assets/arenas/e2.json \
  --no-paper-rows
cp docs/results/extension/model-600.json assets/models/recna-600-e1e3.json
recna fit --arena assets/arenas/e1.json --reservoir 600 --seed 1 --out assets/models/recna-600-dagger.json
echo "wrote assets/models/recna-{100,200,400,600,600-e1e3,600-dagger}.json"
