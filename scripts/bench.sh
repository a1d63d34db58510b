#!/usr/bin/env bash
# Throughput of every hop beside memcpy and a socket baseline, `sacnav-bench` (see --help).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh" && sacnav_build
exec "$SACNAV_BIN/sacnav-bench" "$@"
