#!/usr/bin/env bash
# Trains a policy under `sacnav train` and leaves DIR/report/index.md (see --help).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh" && sacnav_build
exec "$SACNAV_BIN/sacnav" train "$@"
