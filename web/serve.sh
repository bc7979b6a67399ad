#!/usr/bin/env bash
# The main job: builds the static site (web/build.sh installs what it needs)
# and serves it on 127.0.0.1, with the shipped pretrained models.
set -euo pipefail
cd "$(dirname "$0")/.."
bash web/build.sh
port="${PORT:-8000}"
echo "RECNA web demo: http://127.0.0.1:${port}/   (?backend=webgpu or ?backend=webgl to force one; Ctrl-C stops)"
exec python3 -m http.server "$port" --bind 127.0.0.1 --directory web/dist
