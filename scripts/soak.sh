#!/usr/bin/env bash
# A soak under faults, `sacnav soak`: SIGKILLs on a schedule, then the checks (see --help).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh" && sacnav_build
exec "$SACNAV_BIN/sacnav" soak "$@"
