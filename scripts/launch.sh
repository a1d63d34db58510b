#!/usr/bin/env bash
# Starts a run under `sacnav launch`: replay, N collectors, the learner with --learner (see --help).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh" && sacnav_build
exec "$SACNAV_BIN/sacnav" launch "$@"
