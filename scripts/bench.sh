#!/usr/bin/env bash
# Throughput of every hop of the pipeline, in one run, beside the machine's memcpy bandwidth
# and a Unix-socket + postcard baseline:
#
#   scripts/bench.sh [--json FILE] [--frames N] [--sample-seconds S] [--peer]
#
# --peer also times the learner's update written in PyTorch (tests/peer/learner_peer.py) on
# the same network and batch (key learner_peer); the first time, it makes a Python virtual
# environment with tests/peer/requirements.txt (PyTorch from PyPI, about 5 GB) in
# ${SACNAV_PEER_ENV:-target/peer-env}.
#
# Prints a table; with --json also writes the figures (keys: frame_bytes, layout, memcpy_gbps,
# memcpy_samples_gbps, publish, ingest, ingest_disk, bridge, sample, socket_baseline,
# home_generation, sim, learner, learner_paper, learner_peer, render, collector,
# collector_learned, collector_learned_paper, ratios, targets_met).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# What sacnav needs on this machine (scripts/setup.sh), and the processes' environment.
# shellcheck source=env.sh
source "$root/scripts/env.sh"
case "${1:-}" in -h|--help) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exec "${CARGO_TARGET_DIR:-$root/target}/release/sacnav-bench" --help 2>/dev/null || exit 0 ;; esac
args=()
for a in "$@"; do
  if [ "$a" = --peer ]; then
    env_dir=${SACNAV_PEER_ENV:-${CARGO_TARGET_DIR:-$root/target}/peer-env}
    req="$root/tests/peer/requirements.txt"
    if ! cmp -s "$req" "$env_dir/requirements.txt" 2>/dev/null; then
      echo "bench: setting up the PyTorch peer in $env_dir (once)" >&2
      python3 -m venv "$env_dir"
      "$env_dir/bin/pip" install --quiet -r "$req"
      cp "$req" "$env_dir/requirements.txt"
    fi
    args+=(--peer "$env_dir/bin/python")
  else
    args+=("$a")
  fi
done
(cd "$root" && cargo build --release --bins --quiet)
exec "${CARGO_TARGET_DIR:-$root/target}/release/sacnav-bench" "${args[@]}"
