#!/usr/bin/env bash
# The SAC learner's reference check, the pendulum swing-up, `sacnav-learner pendulum` (see --help).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh" && sacnav_build
exec "$SACNAV_BIN/sacnav-learner" pendulum "$@"
