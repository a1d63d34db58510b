#!/usr/bin/env bash
# Throughput of every hop of the pipeline, in one run, beside the machine's memcpy bandwidth
# and a Unix-socket + bincode baseline:
#
#   scripts/bench.sh [--json FILE] [--frames N] [--sample-seconds S]
#
# Prints a table; with --json also writes the figures (keys: frame_bytes, layout, memcpy_gbps,
# memcpy_samples_gbps, publish, ingest, ingest_disk, bridge, sample, socket_baseline,
# home_generation, sim, learner, learner_paper, render, collector, collector_learned,
# collector_learned_paper, ratios, targets_met).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# What sacnav needs on this machine (scripts/setup.sh), and the processes' environment.
# shellcheck source=env.sh
source "$root/scripts/env.sh"
case "${1:-}" in -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exec "${CARGO_TARGET_DIR:-$root/target}/release/sacnav-bench" --help 2>/dev/null || exit 0 ;; esac
(cd "$root" && cargo build --release --bins --quiet)
exec "${CARGO_TARGET_DIR:-$root/target}/release/sacnav-bench" "$@"
