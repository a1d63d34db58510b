#!/usr/bin/env bash
# Evaluates a policy on a fixed, seeded episode set of a split:
#
#   scripts/eval.sh --policy random|roomba|tgt|oracle|learned [--split test|validation|train]
#                   [--mode stuck|slide] [--checkpoint DIR] [--json FILE] [--out DIR]
#
# Prints a Markdown table (SR, SPL, soft SPL, collisions per episode, by goal class and by
# start distance); --json writes the report, --out writes episode pictures and index.md.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# What sacnav needs on this machine (scripts/setup.sh), and the processes' environment.
# shellcheck source=env.sh
source "$root/scripts/env.sh"
(cd "$root" && cargo build --release --bins --quiet)
exec "${CARGO_TARGET_DIR:-$root/target}/release/sacnav-eval" "$@"
