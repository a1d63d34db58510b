#!/usr/bin/env bash
# Builds every binary and runs every test (unit, store, and the process-level kill tests).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# What sacnav needs on this machine (scripts/setup.sh), and the processes' environment.
# shellcheck source=env.sh
source "$root/scripts/env.sh"
cd "$root"

# Targets marked `test = false` build no unit-test harness, so a #[test] in one would never
# run: refuse that before building.
mapfile -t untested < <(
while IFS= read -r manifest; do
  crate=$(dirname "$manifest")
  awk '/^\[lib\]/{s="lib"} /^\[\[bin\]\]/{s="bin"; p=""} /^\[[a-z]/&&!/^\[lib\]/{s=""}
       s=="bin" && /^path *=/{gsub(/.*= *"|"/,""); p=$0}
       /^test *= *false/{ if (s=="lib") print "lib"; else if (s=="bin") print p }' "$manifest" |
    while IFS= read -r target; do
      if [[ $target == lib ]]; then
        grep -rl --include='*.rs' '#\[test\]' "$crate/src" | grep -v -e '/main\.rs$' -e '/bin/' || true
      else
        grep -l '#\[test\]' "$crate/$target" || true
      fi
    done
done < <(find . -name Cargo.toml -not -path './target/*' -not -path '*/target/*'))
if (( ${#untested[@]} )); then
  echo "test.sh: these files hold #[test]s but their target says test = false in its Cargo.toml:" >&2
  printf '  %s\n' "${untested[@]}" >&2
  exit 1
fi

# The TensorBoard test reads the event files back with the tensorboard package's own reader.
if ! python3 -c 'import tensorboard' 2>/dev/null; then
  echo "test.sh: installing the Python package tensorboard (for the event-file test)" >&2
  python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore \
    'tensorboard>=2.15,<3'
fi

# The workspace's default members: every crate but the Python package's, which maturin builds
# below as the extension module it is.
cargo build --release --bins --locked
bin_dir=$(realpath -m "${CARGO_TARGET_DIR:-target}/release")
# What the tests' runs leave in /dev/shm and iceoryx2's directory is a failure: the runs
# present now (a training beside the tests) are noted first and not counted.
snapshot=$(mktemp)
trap 'rm -f "$snapshot"' EXIT
"$bin_dir/sacnav-leftovers" snapshot "$snapshot"
cargo test --release --locked

# The Python package (python/): built by maturin into a virtual environment of its own
# (scripts/env.sh: sacnav_python), then its pytest suite runs against the binaries built above.
sacnav_python
SACNAV_BIN_DIR=$bin_dir "$SACNAV_PYTHON" -m pytest -q "$root/python/tests"

"$bin_dir/sacnav-leftovers" check "$snapshot" --remove --after scripts/test.sh
