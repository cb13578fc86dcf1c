#!/usr/bin/env bash
# One-time (idempotent) set-up of a fresh machine for tograsp: system packages, the wasm32 target,
# the Python venv with the independent test peers, and cargo-fuzz. Safe to run again: each step
# checks first. Used by the README's commands and by .ci/run.
set -euo pipefail
cd "$(dirname "$0")/.."

log() { printf '\n== setup: %s\n' "$*"; }

need_apt=()
# mesa-vulkan-drivers: lavapipe, a software Vulkan device, so the wgpu training test runs here.
for pkg in libhdf5-dev pkg-config python3-venv chromium chromium-driver mesa-vulkan-drivers; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
# Node.js for the front-end build: any packaged node ≥ 18 with npm will do.
command -v npm >/dev/null 2>&1 || need_apt+=(nodejs npm)
if [ ${#need_apt[@]} -gt 0 ]; then
  log "apt packages: ${need_apt[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

if ! rustup target list --installed | grep -q wasm32-unknown-unknown; then
  log "rust target wasm32-unknown-unknown"
  rustup target add wasm32-unknown-unknown
fi
for comp in rustfmt clippy; do
  rustup component list --installed | grep -q "^$comp" || rustup component add "$comp"
done

VENV="${TOGRASP_VENV:-$HOME/.cache/tograsp-venv}"
REQ=tests/peers/requirements.txt
if [ ! -x "$VENV/bin/python" ] || ! cmp -s "$REQ" "$VENV/.tograsp-requirements" 2>/dev/null; then
  log "python venv with the test peers at $VENV"
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q --disable-pip-version-check -r "$REQ"
  cp "$REQ" "$VENV/.tograsp-requirements"
fi

# viser 1.1.1's web client, unchanged, from its wheel (hash-pinned): the bridge serves it at /viser/
# and the viser e2e test drives it.
VISER_CLIENT="${TOGRASP_VISER_CLIENT:-$HOME/.cache/tograsp/viser-1.1.1}"
if [ ! -s "$VISER_CLIENT/index.html" ]; then
  log "viser 1.1.1 web client at $VISER_CLIENT"
  wheels="$(mktemp -d)"
  "$VENV/bin/pip" download -q --disable-pip-version-check --no-deps --require-hashes \
    -r tests/peers/viser-client.txt -d "$wheels"
  mkdir -p "$VISER_CLIENT"
  "$VENV/bin/python" - "$wheels"/viser-1.1.1-py3-none-any.whl "$VISER_CLIENT/index.html" <<'PY'
import sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z, open(sys.argv[2], "wb") as out:
    out.write(z.read("viser/client/build/index.html"))
PY
  rm -rf "$wheels"
fi

if ! command -v cargo-fuzz >/dev/null 2>&1; then
  log "cargo-fuzz"
  cargo install cargo-fuzz --version 0.13.2 --locked -q || cargo install cargo-fuzz --version 0.13.2 -q
fi
# The wasm-bindgen CLI must equal the wasm-bindgen crate pinned in wasm_core/Cargo.toml.
WB=0.2.130
if ! wasm-bindgen --version 2>/dev/null | grep -q "$WB"; then
  log "wasm-bindgen-cli $WB"
  cargo install wasm-bindgen-cli --version "$WB" -q
fi
if ! command -v wasm-pack >/dev/null 2>&1; then
  log "wasm-pack"
  cargo install wasm-pack --version 0.15.1 -q
fi
log "done"
