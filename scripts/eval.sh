#!/usr/bin/env bash
# Evaluates a policy on a fixed, seeded episode set of a split, `sacnav-eval` (see --help).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh" && sacnav_build
exec "$SACNAV_BIN/sacnav-eval" "$@"
