#!/usr/bin/env bash
# Throughput of every hop beside memcpy and a socket baseline, `sacnav-bench` (see --help).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh" && sacnav_build
# The Python package's figures (python_env, python_sample, python_publish) need it installed:
# built into target/python-venv here unless --python names an interpreter that has it.
if [[ " $* " != *" --python"* && " $* " != *" --help "* && " $* " != *" -h "* ]]; then
  sacnav_python
  set -- --python "$SACNAV_PYTHON" "$@"
fi
exec "$SACNAV_BIN/sacnav-bench" "$@"
