#!/usr/bin/env bash
# Everything CI checks, in order: formatting, clippy (warnings denied), the
# core's wasm32 build, all Rust tests (unit tests beside the code, system and
# screenshot tests in tests/), the web build and the browser tests. Installs
# what it needs first (apt packages, rustup target, wasm-bindgen-cli, npm
# packages, Chromium). Run from anywhere.
set -euo pipefail
cd "$(dirname "$0")/.."

# Software adapters for headless rendering (lavapipe, and GL on llvmpipe).
need=()
for pkg in mesa-vulkan-drivers libvulkan1 libegl1 libegl-mesa0 libgl1-mesa-dri; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}"
fi
# Quiet, private runtime dir for Vulkan/EGL loaders.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/recna-xdg-$(id -u)}"
mkdir -p -m 0700 "$XDG_RUNTIME_DIR"

# Toolchain pieces: rustfmt, clippy and the wasm32 target.
rustup component add rustfmt clippy >/dev/null 2>&1 || true
rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown

echo "== rustfmt"
cargo fmt --all -- --check
echo "== clippy (-D warnings)"
cargo clippy --workspace --all-targets --release -- -D warnings
echo "== core builds for wasm32-unknown-unknown"
cargo check -p recna --target wasm32-unknown-unknown --release
cargo clippy -p recna-viewer --target wasm32-unknown-unknown --release -- -D warnings
cargo clippy -p recna-viewer --target wasm32-unknown-unknown --release --no-default-features --features webgl -- -D warnings
echo "== tests"
cargo test --workspace --release

echo "== web site build"
bash web/build.sh
echo "== browser tests (headless Chromium, WebGL2 and WebGPU)"
command -v chromium >/dev/null 2>&1 || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; }
cargo build --release -q -p recna-trainer
node --test tests/browser/
