#!/usr/bin/env bash
# Serves a run's viewer on 127.0.0.1 (watch a policy, drive episodes as a rater):
# `sacnav-viewer` (see --help).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh" && sacnav_build
exec "$SACNAV_BIN/sacnav-viewer" "$@"
