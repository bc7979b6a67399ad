#!/usr/bin/env bash
# RECNA's `recna train` beside ReservoirPy on the same demonstrations
# (`recna collect`, E1, data seed 1: 45,000 samples), 600 units by default:
# installs ReservoirPy 0.4.2 (numpy and scipy pinned too) into a private
# virtual environment, then runs the two alternately ROUNDS times and prints
# every time and the best of each. RECNA's figure is the whole process (CSV
# in, reservoir, fit, model out); ReservoirPy's is reading the CSV with
# numpy, building the reservoir (W and its spectral radius) and the fit,
# without the Python start-up. With OUT, also writes every round, the best
# of each, the versions, the machine and the host's steal on each side of
# every round (Linux's /proc/stat; ReservoirPy's side includes its Python
# start-up, which its seconds do not) to OUT as JSON (a temporary file
# beside it, then a rename; a relative OUT is from the folder it was run in).
# Usage: scripts/compare-reservoirpy.sh [UNITS] [ROUNDS] [OUT]
set -euo pipefail
units=${1:-600}
rounds=${2:-3}
out=${3:-}
out_as_given=$out
if ! [[ "$units" =~ ^[1-9][0-9]*$ && "$rounds" =~ ^[1-9][0-9]*$ ]]; then
  echo "compare-reservoirpy.sh: UNITS and ROUNDS must be whole numbers from 1 (got '$units', '$rounds')" >&2
  exit 2
fi
[ -z "$out" ] || [[ "$out" = /* ]] || out="$(pwd)/$out"
cd "$(dirname "$0")/.."
if [ -n "$out" ] && { [ -L "$out" ] || { [ -e "$out" ] && [ ! -f "$out" ]; }; }; then
  echo "compare-reservoirpy.sh: $out: not a regular file; refusing to replace it" >&2
  exit 2
fi
if [ -n "$out" ] && [ ! -d "$(dirname "$out")" ]; then
  echo "compare-reservoirpy.sh: $out: its folder does not exist" >&2
  exit 2
fi
venv=${VENV:-/tmp/recna-reservoirpy}
work=${WORK:-/tmp/recna-compare}
mkdir -p "$work"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
# Every run, so that a venv made before holds these versions too (pip does
# nothing where they are installed already).
"$venv/bin/pip" install -q "reservoirpy==0.4.2" "numpy==2.4.6" "scipy==1.17.1"
cargo build --release -q -p recna-trainer
recna=target/release/recna
data="$work/e1.csv"
"$recna" collect --arena assets/arenas/e1.json --seed 1 --out "$data" >/dev/null
rows="$work/rounds.jsonl"
: > "$rows"
# The host's steal so far (Linux's /proc/stat, all CPUs), in seconds, or
# null: the time a shared VM's host paused its cores, which slows the side
# of a round it falls in.
hz=$(getconf CLK_TCK 2>/dev/null || echo 100)
steal() {
  awk -v hz="$hz" '$1 == "cpu" && $9 ~ /^[0-9]+$/ { printf "%.2f", $9 / hz; found = 1 } END { if (!found) printf "null" }' /proc/stat 2>/dev/null || printf 'null'
}
# b - a, or null where either is.
took() {
  if [[ $1 == null || $2 == null ]]; then printf 'null'; else awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b - a }'; fi
}
for i in $(seq "$rounds"); do
  steal0=$(steal)
  s=$(date +%s%N)
  if ! said=$("$recna" train --data "$data" --reservoir "$units" --out "$work/model.json" 2>&1); then
    printf '%s\n' "$said" >&2
    exit 1
  fi
  r=$(( $(date +%s%N) - s ))
  steal1=$(steal)
  nmse=$(echo "$said" | sed -n 's/.*NMSE \([0-9.]*\),.*/\1/p')
  rpy=$("$venv/bin/python" scripts/reservoirpy_fit.py "$data" "$units" --json)
  steal2=$(steal)
  # One JSON object, or the round fails here rather than after the last.
  printf '%s' "$rpy" | "$venv/bin/python" -c "import json, sys; json.load(sys.stdin)" || {
    echo "compare-reservoirpy.sh: round $i: reservoirpy_fit.py printed no JSON object: $rpy" >&2
    exit 1
  }
  echo "{\"round\": $i, \"recna_seconds\": $(awk -v r="$r" 'BEGIN { printf "%.6f", r / 1e9 }'), \"recna_nmse\": ${nmse:-null}, \"recna_steal_seconds\": $(took "$steal0" "$steal1"), \"reservoirpy\": $rpy, \"reservoirpy_steal_seconds\": $(took "$steal1" "$steal2")}" >> "$rows"
done
"$venv/bin/python" - "$rows" "$units" "$out" "$out_as_given" <<'EOF'
import json, os, subprocess, sys, time
rows = [json.loads(line) for line in open(sys.argv[1])]
units, out, out_as_given = int(sys.argv[2]), sys.argv[3], sys.argv[4]
for r in rows:
    p = r["reservoirpy"]
    print(f"round {r['round']}: recna train (whole process) {r['recna_seconds']:.3f} s, NMSE {r['recna_nmse']}; "
          f"reservoirpy {p['reservoirpy']}: read CSV {p['read_seconds']:.3f} s, build {p['build_seconds']:.3f} s, "
          f"fit {p['fit_seconds']:.3f} s, total {p['total_seconds']:.3f} s, NMSE {p['nmse']:.4f}; "
          f"host steal {r['recna_steal_seconds']} and {r['reservoirpy_steal_seconds']} s")
best_r = min(r["recna_seconds"] for r in rows)
best_p = min(r["reservoirpy"]["total_seconds"] for r in rows)
print(f"best of {len(rows)} at {units} units: recna train {best_r:.3f} s, ReservoirPy {best_p:.3f} s: "
      f"{best_p / best_r:.1f} times")
if out:
    def git(*a):
        return subprocess.run(["git", *a], capture_output=True, text=True).stdout.strip()
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), None)
    flags = next((l.split(":", 1)[1].split() for l in open("/proc/cpuinfo") if l.startswith("flags")), [])

    def cpu_number(key):
        v = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.split(":", 1)[0].strip() == key), None)
        return int(v) if v is not None and v.isdigit() else None

    result = {
        "command": f"bash scripts/compare-reservoirpy.sh {units} {len(rows)} {out_as_given}",
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "commit": git("rev-parse", "--short", "HEAD"),
        "modified": bool(git("status", "--porcelain", "--untracked-files=no")),
        "cpu": cpu,
        "cpu_family": cpu_number("cpu family"),
        "cpu_model": cpu_number("model"),
        "logical_cores": os.cpu_count(),
        "avx512f": "avx512f" in flags,
        "units": units,
        "samples": rows[0]["reservoirpy"]["samples"],
        "recna": "recna train --reservoir N as a process: CSV in, reservoir, fit, model out",
        "reservoirpy_what": "read the CSV (numpy), build the reservoir (W, its spectral radius), fit; no Python start-up",
        "rounds": rows,
        "best_recna_seconds": best_r,
        "best_reservoirpy_seconds": best_p,
        "times": best_p / best_r,
        "target_times": 20.0,
        "met": best_p / best_r >= 20.0,
    }
    tmp = f"{out}.tmp-{os.getpid()}"
    try:
        with open(tmp, "w") as f:
            json.dump(result, f, indent=2, allow_nan=False)
            f.write("\n")
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    print(f"wrote {out}")
EOF
