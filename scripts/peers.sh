#!/usr/bin/env bash
# A learning peer trained on sacnav's env: `scripts/peers.sh sb3 [ARGS]` runs
# tests/peer/sb3_sac.py (Stable-Baselines3 SAC), `scripts/peers.sh sf [ARGS]` runs
# tests/peer/sf_appo.py train (Sample Factory APPO); each --help lists ARGS. Makes the
# package and the peers' environments first (scripts/env.sh: sacnav_python, sacnav_peers).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
peer=${1:-}
case "$peer" in
  sb3 | sf) shift ;;
  *) echo "usage: scripts/peers.sh sb3|sf [ARGS] (ARGS: --minutes M --dir DIR ..., see --help)" >&2; exit 2 ;;
esac
source "$root/scripts/env.sh" && sacnav_python && sacnav_peers
if [[ $peer == sb3 ]]; then
  exec "$SACNAV_PEER_PYTHON" "$root/tests/peer/sb3_sac.py" "$@"
fi
exec "$SACNAV_PEER_SF_PYTHON" "$root/tests/peer/sf_appo.py" train --score-python "$SACNAV_PEER_PYTHON" "$@"
