#!/usr/bin/env bash
# Builds every binary and runs every test (unit, store, and the process-level kill tests).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
cargo build --release --bins --locked
cargo test --release --workspace --locked
