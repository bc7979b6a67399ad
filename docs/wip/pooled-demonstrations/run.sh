#!/bin/bash
# $1 = name, $2 = data files (comma list)
R=/work/main/target/release/recna
name=$1; data=$2
for r in 1 2 3; do
  $R train --data $data --reservoir 600 --seed $r --out m-$name-$r.json >/dev/null 2>&1
done
for r in 1 2 3; do
  for a in $(seq 2000 2009) e1; do
    if [ $a = e1 ]; then arena=/work/main/assets/arenas/e1.json; else arena=gen$a.json; fi
    $R eval --model m-$name-$r.json --arena $arena --seed $r --out ev-$name-$r-$a >/dev/null 2>&1
  done
done
python3 - "$name" <<'PY'
import json,sys,glob
name=sys.argv[1]
c=s=n=0; e1=0; ne1=0
for f in glob.glob(f"ev-{name}-*/summary.json"):
    d=json.load(open(f))
    if 'e1' in f.split('/')[0].split('-')[-1]:
        ne1+=1; e1+=d['correct']; continue
    n+=1; c+=d['correct']; s+=d['correct'] and d['collisions']<=1
print(f"{name}: validation 2000-2009 correct {c}/{n}, strict {s}/{n}; E1 {e1}/{ne1}")
PY
