#!/usr/bin/env python3
"""Prints NOTE.md's tables from the screens' runs.json files (run it here):
correct, strict, collisions, stuck and the second TS phase without a capture
over the 90 runs in the ten rooms, each screen paired run by run with
`default` (same data seed, reservoir seed and room): gained, lost, and the
sign test's z = (gained - lost) / sqrt(gained + lost); then E1's 9 runs.

`python3 table.py` prints the table of rooms 2500-2509; `python3 table.py
corner` the corner-target rooms 2600-2609 (`corner-*`, paired with
`corner-default`, and the teachers' own row from `corner-teachers`)."""
import json
import math
import sys

SCREENS = [
    ("default", "the default pipeline (`scripts/screen-large-rooms.sh DIR`)"),
    ("cap-0.25", "`--distance-cap 0.25`"),
    ("cap-0.2", "`--distance-cap 0.2`"),
    ("band-0.2", "lateral caps: sensor i reads at most min(0.35, 0.2 / \\|sin θᵢ\\|) (walls beyond 60 d.u. of the path read as far; `patches/band.patch`, `RECNA_BAND=0.2`)"),
    ("band-0.15", "the same at 45 d.u. (`RECNA_BAND=0.15`)"),
    ("prox-0.1", "proximity coding: a distance input reads exp(−d / 0.1) instead of min(d, 0.35) (`patches/proximity.patch`, `RECNA_PROX=0.1`)"),
    ("prox-0.05", "the same with exp(−d / 0.05), the teachers' own near-obstacle feature (`RECNA_PROX=0.05`)"),
    ("fardrop-0.15", "each recorded and labelled run also fed with every obstacle reading beyond 45 d.u. replaced by nothing, the labels kept (`patches/far-drop.patch`, `RECNA_FAR_DROP=0.15`)"),
    ("mirror", "each run also fed mirrored: sensors i ↔ 16 − i, turn and contact side negated (`patches/mirror.patch`, `RECNA_MIRROR=1`)"),
    ("open-500", "an open-floor prior: two runs of 500 steps (EE, TS) with nothing in view and the turn 0 added to every fit (`patches/open-floor.patch`, `RECNA_OPEN_FLOOR=500`)"),
    ("open-500-cap-0.2", "the same with `--distance-cap 0.2` (open floor then reads as all-far more often)"),
    ("gain-1", "`--output-gain 1`"),
    ("gain-2", "`--output-gain 2`"),
    ("behavior-scale-6", "`--behavior-scale 6`"),
    ("leak-0.5", "`--leak-rate 0.5`"),
    ("sr-0.6", "`--spectral-radius 0.6`"),
    ("policy-noise-2", "RECNA's turn plus N(0, 2°²) at every step it drives, DAgger rollouts included (`patches/policy-noise.patch`, `RECNA_POLICY_NOISE=2`)"),
    ("policy-noise-5", "the same with 5° (`RECNA_POLICY_NOISE=5`)"),
    ("policy-noise-10", "the same with 10°, about the teachers' own spread of turns in E2 (sd 9.7°; `RECNA_POLICY_NOISE=10`)"),
    ("dagger-arenas-1000-1004", "beyond the paper: the five DAgger rounds roll out in generated training rooms 1000-1004 (240 × 180) instead of E1 (`--dagger-arenas 1000,1001,1002,1003,1004`)"),
    ("far-wall-0.15", "each recorded and labelled run also fed with every obstacle reading beyond 45 d.u. pushed out of range (read at the cap, still an obstacle: what open floor shows), the labels kept (`patches/far-wall.patch`, `RECNA_FAR_WALL=0.15`; `fardrop` made those readings *nothing*, which no room within the sensors' 300 d.u. shows)"),
    ("far-wall-0.25", "the same beyond 75 d.u. (`RECNA_FAR_WALL=0.25`)"),
    ("size-1000", "1,000 units (`--sizes 1000`)"),
    ("target-weight-4", "weighted least squares: every TS row in which a colour sensor sees a target counts 4 times in the fit (`patches/readout-rows.patch`, `RECNA_TW=4`)"),
    ("readout-inputs", "the readout also reads the 35 inputs of the step, not only the state (Jaeger's [x; u] readout; `patches/readout-rows.patch`, `RECNA_UIN=1`)"),
    ("ts-veer-right-0.3", "a searching TS teacher: with no target in any sensor's view it veers right by 0.3° a step (against E1's TS mean turn of +0.31° a step, which RECNA's TS loop in open floor repeats), in conditioning, recording and DAgger's labels (`patches/ts-veer.patch`, `RECNA_TS_DRIFT=-0.3`)"),
    ("ts-veer-right-0.6", "the same at 0.6° a step (`RECNA_TS_DRIFT=-0.6`)"),
    ("ts-veer-left-0.3", "the same to the left, 0.3° a step (`RECNA_TS_DRIFT=0.3`)"),
    ("reset-at-switch", "beyond the paper: RECNA's state goes back to zero when the behaviour changes, as each recorded stage's states start from zero in the fit (DAgger's rollouts included; `patches/reset-at-switch.patch`, `RECNA_RESET_SWITCH=1`)"),
]

CORNER_SCREENS = [
    ("corner-default", "the default pipeline (`ROOMS=\"2600 2609\" ROOM_FLAGS=\"--size 320x240 --target-separation 0.8\" scripts/screen-large-rooms.sh DIR`)"),
    ("corner-teachers", "the teacher pairs themselves, the ceiling (`... --methods teachers`; the same pairs as `corner-default`'s)"),
    ("corner-prox-0.05", "proximity coding, exp(−d / 0.05) (`patches/proximity.patch`, `RECNA_PROX=0.05`)"),
    ("corner-size-1000", "1,000 units (`--sizes 1000`)"),
    ("corner-policy-noise-5", "RECNA's turn plus N(0, 5°²) (`patches/policy-noise.patch`, `RECNA_POLICY_NOISE=5`)"),
    ("corner-gain-2", "`--output-gain 2`"),
    ("corner-prox-0.05-contact-5", "proximity coding with the contact input after 5 blocked steps (`--proximity 0.05 --contact-after 5`; made with the patch and `--contact-after 5`; the flags gave the same bits on the one model checked)"),
    ("corner-prox-0.05-contact-2", "the same after 2 blocked steps, the default since (`--proximity 0.05 --contact-after 2`)"),
    ("corner-new-prox-0.1", "on the new default (commit `583788d`): proximity length 0.1 (`--proximity 0.1`)"),
    ("corner-new-prox-0.03", "on the new default: proximity length 0.03 (`--proximity 0.03`)"),
    ("corner-new-target-input-6", "on the new default: targets read at 6 (`--target-input 6`)"),
    ("corner-new-prox-0.02", "on the new default (commit `e3c3fb9`, the same pipeline): proximity length 0.02 (`--proximity 0.02`)"),
    ("corner-new-latch-prox-0.02", "proximity length 0.02 with the contact input's side latched for the blocked streak (`patches/latch.patch`, `RECNA_LATCH=1 ... --proximity 0.02`; commit `7bfb94d`)"),
]


# The method a screen's row reads from its runs.json (its flags' `--methods`
# follow the script's `dagger`, so `corner-teachers` holds both).
METHOD = {"corner-teachers": "teachers"}


def load(name):
    runs = json.load(open(f"{name}/runs.json"))["runs"]
    method = METHOD.get(name, "dagger")
    return {
        (r["data_seed"], r["reservoir_seed"], r["summary"]["arena"]): r["summary"] for r in runs if r["method"] == method
    }


def paired(new, base, keys, ok):
    up = sum(1 for k in keys if ok(new[k]) and not ok(base[k]))
    down = sum(1 for k in keys if ok(base[k]) and not ok(new[k]))
    z = (up - down) / math.sqrt(up + down) if up + down else 0.0
    return f"+{up} −{down}, z = {z:.1f}".replace("z = -", "z = −")


def main():
    corner = sys.argv[1:] == ["corner"]
    screens = CORNER_SCREENS if corner else SCREENS
    first = screens[0][0]
    base = load(first)
    rooms = [k for k in base if k[2].startswith("gen")]
    n = len(rooms)
    print(f"| Screen | What changed | Correct | Strict | Collisions a run | Stuck | 2nd TS phase without a capture | Paired with `{first}`: correct; strict (gained, lost, z) | E1 correct / strict |")
    print("|---|---|---:|---:|---:|---:|---:|---|---:|")
    for name, what in screens:
        d = load(name)
        correct = sum(d[k]["correct"] for k in rooms)
        strict = sum(d[k]["strict"] for k in rooms)
        collisions = sum(d[k]["collisions"] for k in rooms) / n
        stuck = sum(any(p["stuck"] for p in d[k]["phases"]) for k in rooms)
        second_ts = sum(
            1 for k in rooms
            if not d[k]["correct"] and [p for p in d[k]["phases"] if p["behavior"] == "ts"][1]["captures"] == 0
        )
        pair = "—" if name == first else (
            f"{paired(d, base, rooms, lambda s: s['correct'])}; {paired(d, base, rooms, lambda s: s['strict'])}"
        )
        e1 = [k for k in d if k[2] == "E1"]
        e1c = sum(d[k]["correct"] for k in e1)
        e1s = sum(d[k]["strict"] for k in e1)
        print(f"| `{name}` | {what} | {100 * correct / n:.0f} % | {100 * strict / n:.0f} % | {collisions:.2f} | "
              f"{100 * stuck / n:.0f} % | {100 * second_ts / n:.0f} % | {pair} | {e1c}/{len(e1)} / {e1s}/{len(e1)} |")


if __name__ == "__main__":
    main()
