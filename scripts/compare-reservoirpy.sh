#!/usr/bin/env bash
# RECNA's `recna train` beside ReservoirPy on the same demonstrations
# (`recna collect`, E1, data seed 1: 45,000 samples), 600 units by default:
# installs ReservoirPy 0.4.2 into a private virtual environment, then runs
# the two alternately ROUNDS times and prints every time and the best of
# each. RECNA's figure is the whole process (CSV in, reservoir, fit, model
# out); ReservoirPy's is reading the CSV with numpy, building the reservoir
# (W and its spectral radius) and the fit, without the Python start-up.
# Usage: scripts/compare-reservoirpy.sh [UNITS] [ROUNDS]
set -euo pipefail
cd "$(dirname "$0")/.."
units=${1:-600}
rounds=${2:-3}
venv=${VENV:-/tmp/recna-reservoirpy}
work=${WORK:-/tmp/recna-compare}
mkdir -p "$work"
if ! "$venv/bin/python" -c "import reservoirpy" 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "reservoirpy==0.4.2"
fi
cargo build --release -q -p recna-trainer
recna=target/release/recna
data="$work/e1.csv"
[ -f "$data" ] || "$recna" collect --arena assets/arenas/e1.json --seed 1 --out "$data" >/dev/null
results=()
for i in $(seq "$rounds"); do
  s=$(date +%s%N)
  "$recna" train --data "$data" --reservoir "$units" --out "$work/model.json" >/dev/null
  r=$(( ($(date +%s%N) - s) / 1000000 ))
  line=$("$venv/bin/python" scripts/reservoirpy_fit.py "$data" "$units")
  p=$(echo "$line" | sed -n 's/.*total \([0-9.]*\) s.*/\1/p')
  echo "round $i: recna train (whole process) $(awk -v r="$r" 'BEGIN { printf "%.3f", r / 1000 }') s; $line"
  results+=("$r $p")
done
printf '%s\n' "${results[@]}" | awk -v n="$units" '
  { r = $1 / 1000; if (NR == 1 || r < br) br = r; if (NR == 1 || $2 < bp) bp = $2 }
  END { printf "best of %d at %d units: recna train %.3f s, ReservoirPy %.3f s: %.1f times\n", NR, n, br, bp, bp / br }'
