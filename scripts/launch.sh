#!/usr/bin/env bash
# Starts a sacnav run: one replay, N collectors and optionally the learner, supervised by
# `sacnav launch` (see `scripts/launch.sh --help` for the options, the restart rules and the
# exit status).
#
#   scripts/launch.sh [--collectors N] [--seconds S] [--source synthetic|sim] [--dir DIR]
#                     [--config FILE] [--learner] ...
#
# Environment: SACNAV_BIN, a directory with prebuilt sacnav binaries (default: build
# target/release with cargo).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# What sacnav needs on this machine (scripts/setup.sh), and the processes' environment.
# shellcheck source=env.sh
source "$root/scripts/env.sh"
if [[ -z ${SACNAV_BIN:-} ]]; then
  (cd "$root" && cargo build --release --bins --quiet)
  export SACNAV_BIN=${CARGO_TARGET_DIR:-$root/target}/release
fi
exec "$SACNAV_BIN/sacnav" launch "$@"
