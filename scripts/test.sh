#!/usr/bin/env bash
# Sets everything up and runs every test: formatting, clippy, native tests, wasm tests in
# Node, and the Node smoke test of the nodejs package.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export PATH="$HOME/.cargo/bin:$PATH"
step() { printf '\n== %s\n' "$*"; }

step "cargo fmt --check"
cargo fmt --all -- --check
step "cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets -- -D warnings
step "cargo test"
cargo test
step "wasm-pack test --node"
wasm-pack test --node
step "Node: the nodejs package (WalkerEnv from JavaScript)"
wasm-pack build --target nodejs --release --out-dir target/pkg-node --no-pack
node tests/node/smoke.mjs target/pkg-node
echo
echo "all tests passed"
