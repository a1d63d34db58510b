# Sourced by the other scripts before they build or start anything: first scripts/setup.sh
# (the packages sacnav needs, installed as root or named), then what every sacnav process they
# start gets in its environment.
"$(dirname "${BASH_SOURCE[0]}")/setup.sh" || exit 1

# Mesa's Vulkan driver prints "error: XDG_RUNTIME_DIR is invalid or not set in the environment."
# each time a process opens it without a runtime directory of its own (headless machines,
# containers, cron); a private one (0700, this user's) keeps healthy runs free of such lines.
if [[ -z ${XDG_RUNTIME_DIR:-} || ! -d $XDG_RUNTIME_DIR || ! -O $XDG_RUNTIME_DIR ]]; then
  XDG_RUNTIME_DIR=${TMPDIR:-/tmp}/sacnav-runtime-$(id -u)
  mkdir -p -m 700 "$XDG_RUNTIME_DIR"
  if [[ ! -O $XDG_RUNTIME_DIR ]]; then
    echo "sacnav: $XDG_RUNTIME_DIR belongs to another user; set XDG_RUNTIME_DIR to a folder of yours" >&2
    exit 1
  fi
  export XDG_RUNTIME_DIR
fi

# What the scripts and the processes they start create is this user's alone (files 0600,
# folders 0700): run directories, logs, pid files, reports, shards.
umask 077

# sacnav_build: the directory of the sacnav binaries in SACNAV_BIN, exported for the programs
# the scripts start: as given, else target/release (or $CARGO_TARGET_DIR/release), built first
# with cargo (seconds when nothing changed).
sacnav_build() {
  if [[ -z ${SACNAV_BIN:-} ]]; then
    local root
    root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
    (cd "$root" && cargo build --release --bins --quiet) || return 1
    SACNAV_BIN=$(cd "$root" && realpath -m "${CARGO_TARGET_DIR:-target}/release")
  fi
  export SACNAV_BIN
}

# sacnav_python: the Python package (python/) built by maturin and installed into a virtual
# environment of its own, target/python-venv (or under $CARGO_TARGET_DIR), with NumPy,
# Gymnasium and pytest; sets SACNAV_PYTHON to its interpreter. A minute or two the first time,
# seconds when nothing changed.
sacnav_python() {
  local root target venv
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
  target=$(cd "$root" && realpath -m "${CARGO_TARGET_DIR:-target}")
  venv="$target/python-venv"
  if [[ ! -x $venv/bin/python ]]; then
    echo "sacnav: making the virtual environment $venv" >&2
    python3 -m venv "$venv" || return 1
  fi
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    'maturin>=1.16,<2' 'numpy>=1.21' 'gymnasium>=1.0,<2' 'pytest>=7' || return 1
  rm -rf "$target/wheels"
  (cd "$root/python" && "$venv/bin/maturin" build --release --locked --quiet \
    --out "$target/wheels") || return 1
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall \
    --no-deps "$target"/wheels/sacnav-*.whl || return 1
  SACNAV_PYTHON="$venv/bin/python"
  export SACNAV_PYTHON
}

# sacnav_peers: the learning peers' virtual environments (after sacnav_python, whose wheel
# they install): target/peer-env (PyTorch, Stable-Baselines3, Gymnasium 1.x, Sample Factory's
# model code) and target/peer-sf-env (Sample Factory 2.1.1 with the Gymnasium 0.29 and NumPy 1.x
# it requires, PyTorch from peer-env). About 5 GB the first time (PyTorch's CUDA wheels).
sacnav_peers() {
  local root target env sf site pip
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
  target=$(cd "$root" && realpath -m "${CARGO_TARGET_DIR:-target}")
  env="$target/peer-env" sf="$target/peer-sf-env"
  pip=(-m pip install --quiet --disable-pip-version-check)
  [[ -x $env/bin/python ]] || python3 -m venv "$env" || return 1
  "$env/bin/python" "${pip[@]}" -r "$root/tests/peer/requirements.txt" \
    -r "$root/tests/peer/requirements-learning.txt" || return 1
  "$env/bin/python" "${pip[@]}" --no-deps sample-factory==2.1.1 || return 1
  [[ -x $sf/bin/python ]] || python3 -m venv "$sf" || return 1
  grep -v '^sample-factory' "$root/tests/peer/requirements-sf.txt" >"$target/requirements-sf-deps.txt"
  "$sf/bin/python" "${pip[@]}" -r "$target/requirements-sf-deps.txt" || return 1
  "$sf/bin/python" "${pip[@]}" --no-deps sample-factory==2.1.1 || return 1
  site=$("$env/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
  echo "$site" >"$("$sf/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/zz-peer-env-torch.pth"
  for py in "$env/bin/python" "$sf/bin/python"; do
    "$py" "${pip[@]}" --force-reinstall --no-deps "$target"/wheels/sacnav-*.whl || return 1
  done
  [[ -x $target/peer-reverb-env/bin/python ]] || python3 -m venv "$target/peer-reverb-env" || return 1
  "$target/peer-reverb-env/bin/python" "${pip[@]}" -r "$root/tests/peer/requirements-reverb.txt" || return 1
  SACNAV_PEER_PYTHON="$env/bin/python" SACNAV_PEER_SF_PYTHON="$sf/bin/python"
  SACNAV_PEER_REVERB_PYTHON="$target/peer-reverb-env/bin/python"
  export SACNAV_PEER_PYTHON SACNAV_PEER_SF_PYTHON SACNAV_PEER_REVERB_PYTHON
}
