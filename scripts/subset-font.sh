#!/usr/bin/env bash
# Rebuilds assets/fonts/DejaVuSans-subset.ttf, the font the viewer embeds,
# from the full DejaVu Sans beside it: Basic Latin, Latin-1, Latin Extended-A,
# general punctuation, arrows and the math signs the labels use (−, ≈, ≠, ≤,
# ≥), with every name record kept (the licence travels with it). The
# viewer's rasteriser (ab_glyph) reads outlines and advances only, so the
# hinting programs and the OpenType layout tables (GPOS, GSUB, GDEF, MATH)
# are left out: 32 KB instead of 760 KB (69 KB with them). Other characters
# in a user's arena or model name draw as the font's missing-glyph box (the
# .notdef outline is kept for that). Needs Python 3 (fonttools
# goes into a private virtual environment).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${VENV:-/tmp/recna-fonttools}
[ -x "$venv/bin/pyftsubset" ] || { python3 -m venv "$venv" && "$venv/bin/pip" install -q fonttools; }
"$venv/bin/pyftsubset" assets/fonts/DejaVuSans.ttf \
  --unicodes="U+0020-007E,U+00A0-017F,U+2010-2027,U+2030-203A,U+2190-2193,U+2212,U+2248,U+2260,U+2264,U+2265" \
  --no-hinting --layout-features='' --drop-tables+=GPOS,GSUB,GDEF,MATH,FFTM \
  --notdef-outline --name-IDs='*' --name-languages='*' \
  --output-file=assets/fonts/DejaVuSans-subset.ttf
ls -l assets/fonts/DejaVuSans-subset.ttf
