#!/usr/bin/env bash
# Throughput of every hop of the pipeline, in one run, beside the machine's memcpy bandwidth
# and a Unix-socket + bincode baseline:
#
#   scripts/bench.sh [--json FILE] [--frames N] [--sample-seconds S]
#
# Prints a table; with --json also writes the figures (keys: memcpy_gbps, frame_bytes,
# publish, ingest, ingest_disk, bridge, sample, socket_baseline, ratios, targets_met).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# What sacnav needs on this machine (scripts/setup.sh), and the processes' environment.
# shellcheck source=env.sh
source "$root/scripts/env.sh"
case "${1:-}" in -h|--help) sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; exec "$root/target/release/sacnav-bench" --help 2>/dev/null || exit 0 ;; esac
(cd "$root" && cargo build --release --bins --quiet)
exec "${CARGO_TARGET_DIR:-$root/target}/release/sacnav-bench" "$@"
