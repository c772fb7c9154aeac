#!/usr/bin/env bash
# Installs what a fresh machine lacks for Walker Lab, and skips what is present.
# Idempotent: safe to run before every command. See ../shared/TOOLCHAIN.md for why each pin.
set -euo pipefail

WASM_BINDGEN_VERSION=0.2.130
WASM_PACK_VERSION=0.15.1

log() { printf '[setup] %s\n' "$*" >&2; }

export PATH="$HOME/.cargo/bin:$PATH"

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  log "adding rustup target wasm32-unknown-unknown"
  rustup target add wasm32-unknown-unknown
fi

if ! rustup component list --installed 2>/dev/null | grep -q '^clippy'; then
  log "adding clippy"; rustup component add clippy
fi
if ! rustup component list --installed 2>/dev/null | grep -q '^rustfmt'; then
  log "adding rustfmt"; rustup component add rustfmt
fi

if ! command -v wasm-bindgen >/dev/null 2>&1 \
   || ! wasm-bindgen --version | grep -q " $WASM_BINDGEN_VERSION\$"; then
  log "installing wasm-bindgen-cli $WASM_BINDGEN_VERSION (~4 min)"
  # Without --locked: with it a locked sub-dependency is missing from the registry here.
  cargo install wasm-bindgen-cli --version "=$WASM_BINDGEN_VERSION"
fi

if ! command -v wasm-pack >/dev/null 2>&1 \
   || ! wasm-pack --version | grep -q " $WASM_PACK_VERSION\$"; then
  log "installing wasm-pack $WASM_PACK_VERSION (~2 min)"
  cargo install wasm-pack --version "=$WASM_PACK_VERSION" --locked
fi

command -v node >/dev/null 2>&1 || { log "node is required (Node.js 20)"; exit 1; }

apt_updated=
apt_install() {
  export DEBIAN_FRONTEND=noninteractive
  [[ -n "$apt_updated" ]] || { apt-get update -qq; apt_updated=1; }
  apt-get install -y -qq "$@" >/dev/null
}

# The native render test (tests/render.rs) draws with wgpu on lavapipe, Mesa's CPU Vulkan driver.
if [[ ! -e /usr/share/vulkan/icd.d/lvp_icd.x86_64.json && ! -e /usr/share/vulkan/icd.d/lvp_icd.aarch64.json ]]; then
  log "installing lavapipe (mesa-vulkan-drivers, libvulkan1) for the GPU render test"
  apt_install mesa-vulkan-drivers libvulkan1
fi

# The site's precompressed .br copies (scripts/build-site.sh, which serve.sh runs): Debian's brotli
# CLI. gzip, for the .gz copies, is part of every Debian.
if ! command -v brotli >/dev/null 2>&1; then
  log "installing Debian's brotli for the site's .br copies"
  apt_install brotli
fi

# The browser tests (scripts/test.sh passes --browser): Debian's Chromium, and playwright-core
# from npm to drive it (never `npx playwright install`, which downloads a browser).
if [[ "${1:-}" == "--browser" ]]; then
  if ! command -v chromium >/dev/null 2>&1; then
    log "installing Debian's chromium (~1 min)"
    apt_install chromium
  fi
  if [[ ! -d node_modules/playwright-core ]]; then
    log "installing playwright-core (npm ci)"
    npm ci --no-audit --no-fund --silent
  fi
fi
