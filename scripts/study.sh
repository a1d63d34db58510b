#!/usr/bin/env bash
# Runs a study under `sacnav study` (every arm x seed trained and evaluated, resumable) and
# leaves its tables and figures in the results folder (see --help).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh" && sacnav_build
exec "$SACNAV_BIN/sacnav" study "$@"
