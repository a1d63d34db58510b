#!/usr/bin/env bash
# Checks that this machine has what sacnav needs besides a Rust toolchain, and installs what is
# missing when it can (as root, with apt-get):
#
#   scripts/setup.sh [--check]
#
# - a C compiler and the C library's headers, for iceoryx2's build scripts (gcc, libc6-dev);
# - setsid, with which the launcher gives each process its own session (util-linux);
# - a Vulkan loader and a Vulkan driver for the camera renderer: a GPU's, or on a machine
#   without one Mesa's software renderer lavapipe (libvulkan1, mesa-vulkan-drivers);
# - a TrueType font for the training report's plots (fonts-dejavu-core; SACNAV_FONT=FILE names
#   another);
# - Chromium and its WebDriver server, for the viewer's test in a real browser (chromium,
#   chromium-driver).
#
# Prints nothing and exits 0 when all is there. Otherwise, as root with apt-get it installs the
# missing packages; without root (or with --check) it prints the command that would and exits
# 1. .ci/run runs it first, and scripts/env.sh, which launch.sh, train.sh, test.sh and the
# other scripts source before they build anything.
set -euo pipefail

case "${1:-}" in
  --check) install=0 ;;
  "") install=1 ;;
  -h|--help) awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; exit 0 ;;
  *) echo "setup.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
esac

any() { local f; for f in "$@"; do [[ -e $f ]] && return 0; done; return 1; }

missing() {
  local need=()
  command -v cc >/dev/null || command -v gcc >/dev/null || need+=(gcc)
  any /usr/include/stdio.h || need+=(libc6-dev)
  command -v setsid >/dev/null || need+=(util-linux)
  shopt -s nullglob
  any /usr/lib/*/libvulkan.so.1 /lib/*/libvulkan.so.1 /usr/lib64/libvulkan.so.1 /usr/lib/libvulkan.so.1 ||
    need+=(libvulkan1)
  # A driver: one the Vulkan loader finds in its folders, or one the environment names.
  local named=()
  IFS=: read -r -a named <<<"${VK_DRIVER_FILES:-}:${VK_ICD_FILENAMES:-}"
  any /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json /usr/local/share/vulkan/icd.d/*.json \
    "${named[@]}" || need+=(mesa-vulkan-drivers)
  shopt -u nullglob
  if [[ -n ${SACNAV_FONT:-} ]]; then
    [[ -f $SACNAV_FONT ]] || { echo "setup.sh: SACNAV_FONT=$SACNAV_FONT is not a file" >&2; exit 1; }
  else
    any /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf /usr/share/fonts/dejavu/DejaVuSans.ttf \
      /usr/share/fonts/TTF/DejaVuSans.ttf /usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf \
      /usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf \
      /usr/share/fonts/truetype/freefont/FreeSans.ttf || need+=(fonts-dejavu-core)
  fi
  command -v chromium >/dev/null || command -v chromium-browser >/dev/null || need+=(chromium)
  command -v chromedriver >/dev/null || need+=(chromium-driver)
  echo "${need[*]}"
}

need=$(missing)
[[ -z $need ]] && exit 0
command="apt-get install -y --no-install-recommends $need"
if (( install )) && [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
  echo "setup.sh: installing $need" >&2
  apt-get update -qq
  # shellcheck disable=SC2086 # the package names are words
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $need >/dev/null
  still=$(missing)
  [[ -z $still ]] || { echo "setup.sh: still missing after the install: $still" >&2; exit 1; }
  exit 0
fi
echo "setup.sh: sacnav needs packages this machine lacks: $need" >&2
echo "setup.sh: install them as root (Debian or Ubuntu): $command" >&2
exit 1
