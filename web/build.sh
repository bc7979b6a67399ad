#!/usr/bin/env bash
# Builds the static site into web/dist/: the viewer as wasm (wasm-bindgen,
# then wasm-opt from npm binaryen when available), the page, the arenas and
# the pretrained models. Relative URLs only, so any static host and sub-path
# works. Installs what it needs (rustup target, matching wasm-bindgen-cli,
# npm binaryen).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
want=$(awk '/^name = "wasm-bindgen"$/{getline; gsub(/version = |"/, ""); print; exit}' Cargo.lock)
have=$(wasm-bindgen --version 2>/dev/null | awk '{print $2}' || true)
if [ "$have" != "$want" ]; then
  echo "installing wasm-bindgen-cli $want (a few minutes, once)"
  cargo install -q wasm-bindgen-cli --version "$want"
fi
if [ ! -x web/node_modules/.bin/wasm-opt ]; then
  (cd web && npm install --silent --no-audit --no-fund)
fi
# Where cargo puts it: CARGO_TARGET_DIR, build.target-dir or target/.
target_dir=$(cargo metadata --format-version 1 --no-deps | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')
dist=web/dist
rm -rf "$dist"
mkdir -p "$dist/arenas" "$dist/models"
# Two modules: pkg/ draws on WebGPU only (the workers and WebGPU browsers
# load it); pkg-webgl/ on WebGL2 only (see web/main.js).
module() {
  local out=$1
  shift
  cargo build --profile web --target wasm32-unknown-unknown -p recna-viewer --lib "$@"
  mkdir -p "$dist/$out"
  wasm-bindgen --target web --no-typescript --out-dir "$dist/$out" "$target_dir/wasm32-unknown-unknown/web/recna_viewer.wasm"
  if [ -x web/node_modules/.bin/wasm-opt ]; then
    # --optimize-added-constants-propagate folds a pointer's constant
    # offsets into the loads' and stores' offset fields (V8 then addresses
    # each in one instruction, not an add and a load); --low-memory-unused
    # is its premise, that nothing lives in the first 1 KiB (Rust's stack
    # comes first, growing down from 1 MiB, so only a stack within 1 KiB of
    # overflowing would reach it). The same arithmetic on the same values,
    # so the same bits (the browser tests compare them with native).
    web/node_modules/.bin/wasm-opt -Oz --low-memory-unused --optimize-added-constants-propagate --strip-debug --strip-producers --enable-simd --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext --enable-mutable-globals \
      "$dist/$out/recna_viewer_bg.wasm" -o "$dist/$out/recna_viewer_bg.opt.wasm"
    mv "$dist/$out/recna_viewer_bg.opt.wasm" "$dist/$out/recna_viewer_bg.wasm"
  fi
}
module pkg
module pkg-webgl --no-default-features --features webgl
cp web/index.html web/main.js web/editor.js web/worker.js web/style.css "$dist/"
cp assets/arenas/e1.json assets/arenas/e2.json assets/arenas/e3.json "$dist/arenas/"
cp assets/models/recna-*.json "$dist/models/"
mkdir -p "$dist/results"
cp docs/results/table.json "$dist/results/"
sizes() {
  local f="$dist/$1/recna_viewer_bg.wasm"
  echo "$(stat -c %s "$f") bytes, $(gzip -9 -c "$f" | wc -c) gzipped"
}
echo "built $root/$dist (wasm: WebGPU $(sizes pkg); WebGL2 $(sizes pkg-webgl))"
