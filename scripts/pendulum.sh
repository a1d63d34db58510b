#!/usr/bin/env bash
# The reference check of the SAC learner: the pendulum swing-up (Gym's Pendulum-v1 dynamics,
# reward and 200-step episodes), its frames written into a replay store and trained on crops
# from the sampler, on burn's CPU backend.
#
#   scripts/pendulum.sh [--steps N] [--json FILE] [--seed S] [--hidden 256,256]
#
# Prints the learning curve (mean return of the last 10 episodes after every episode) and the
# final figure; --json writes {"steps", "final_mean_return", "curve": [[step, mean], ...], ...}.
# Public SAC implementations reach about -150 to -200 within 20,000 steps (the default).
set -euo pipefail
case "${1:-}" in -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;; esac
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# What sacnav needs on this machine (scripts/setup.sh), and the processes' environment.
# shellcheck source=env.sh
source "$root/scripts/env.sh"
(cd "$root" && cargo build --release --bins --quiet)
exec "${CARGO_TARGET_DIR:-$root/target}/release/sacnav-learner" pendulum "$@"
