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
