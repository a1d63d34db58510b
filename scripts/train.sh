#!/usr/bin/env bash
# Trains a navigation policy and leaves a report, through `sacnav train`: replay, learner and
# learned collectors for M minutes, held-out evaluations of the newest checkpoint while it
# trains (the best one kept in report/best/), then that checkpoint, the last one and the
# baselines on the same test episodes; DIR/report/index.md shows it all. Ctrl-C ends the
# training early and still makes the final evaluation and the report.
#
#   scripts/train.sh --minutes M --dir DIR [--config FILE] [--collectors N] [--envs E]
#
# `scripts/train.sh --help` lists every option. Environment: SACNAV_BIN, a directory with
# prebuilt sacnav binaries (default: build target/release with cargo).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# What sacnav needs on this machine (scripts/setup.sh), and the processes' environment.
# shellcheck source=env.sh
source "$root/scripts/env.sh"
if [[ -z ${SACNAV_BIN:-} ]]; then
  (cd "$root" && cargo build --release --bins --quiet)
  export SACNAV_BIN=${CARGO_TARGET_DIR:-$root/target}/release
fi
exec "$SACNAV_BIN/sacnav" train "$@"
