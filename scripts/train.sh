#!/usr/bin/env bash
# Trains a navigation policy and leaves a report: replay, learner and learned collectors for M
# minutes, held-out evaluations of the newest checkpoint while it trains (the best one kept in
# report/best/), then that checkpoint, the last one and the baselines on the same test episodes.
#
#   scripts/train.sh --minutes M --dir DIR [--config FILE] [--collectors N] [--envs E]
#
# DIR/report/ then holds curve.png (held-out success and SPL, the collectors' recent success
# and return, against environment steps and wall time), final.json and final.md (learned,
# learned-last, random, roomba, tgt, oracle on the same test episodes), episodes/ (pictures
# of the learned policy) and index.md, which shows it all. DIR must not hold an earlier run.
# Ctrl-C ends the training early and still makes the final evaluation and the report.
set -euo pipefail

usage() {
  # The comment block at the top of this file.
  awk 'NR > 1 && /^#/ { print; next } NR > 1 { exit }' "$0" | sed 's/^# \{0,1\}//'
  cat <<'TXT'

Options:
  --minutes M        training time in minutes (default 60)
  --seconds S        training time in seconds instead (for short checks)
  --dir DIR          run directory, new or empty (default runs/train)
  --config FILE      TOML config for every process (default: built-in defaults, the paper's task)
  --collectors N     collector processes (default 1)
  --envs E           environments each collector steps together (default 8)
  --evals K          held-out evaluations while training, evenly spaced (default 10)
  --heldout-episodes P   episodes per floor of the validation split for each of them (default 10)
  --final-episodes Q     episodes per floor of the test split for the final table (default 10)
  -h, --help         this text

Environment: SACNAV_BIN, a directory with prebuilt sacnav binaries (default: build
target/release with cargo).
TXT
}

minutes=60 seconds="" dir=runs/train config="" collectors=1 envs=8 evals=10 heldout=10 final=10
while [[ $# -gt 0 ]]; do
  case "$1" in
    --minutes) minutes=${2:?--minutes needs a value}; shift 2 ;;
    --seconds) seconds=${2:?--seconds needs a value}; shift 2 ;;
    --dir) dir=${2:?--dir needs a value}; shift 2 ;;
    --config) config=${2:?--config needs a value}; shift 2 ;;
    --collectors) collectors=${2:?--collectors needs a value}; shift 2 ;;
    --envs) envs=${2:?--envs needs a value}; shift 2 ;;
    --evals) evals=${2:?--evals needs a value}; shift 2 ;;
    --heldout-episodes) heldout=${2:?--heldout-episodes needs a value}; shift 2 ;;
    --final-episodes) final=${2:?--final-episodes needs a value}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "train.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
positive() { [[ $2 =~ ^[0-9]+$ && $2 -ge 1 ]] || { echo "train.sh: $1 must be a positive integer, got '$2'" >&2; exit 2; }; }
positive --minutes "$minutes"
[[ -z $seconds ]] || positive --seconds "$seconds"
positive --collectors "$collectors"
positive --envs "$envs"
positive --evals "$evals"
positive --heldout-episodes "$heldout"
positive --final-episodes "$final"
[[ -z $config || -f $config ]] || { echo "train.sh: config file '$config' does not exist" >&2; exit 2; }
total=${seconds:-$((minutes * 60))}

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# What sacnav needs on this machine (scripts/setup.sh), and the processes' environment.
# shellcheck source=env.sh
source "$root/scripts/env.sh"
if [[ -n ${SACNAV_BIN:-} ]]; then
  bin=$SACNAV_BIN
else
  (cd "$root" && cargo build --release --bins --quiet)
  bin=${CARGO_TARGET_DIR:-$root/target}/release
fi
# The report's plots need a font: find out now, not after the training.
"$bin/sacnav-report" check-font >/dev/null || exit 1

if [[ -d $dir && -n $(ls -A "$dir" 2>/dev/null) ]]; then
  echo "train.sh: $dir already holds a run; give a new --dir (or remove it)" >&2
  exit 2
fi
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
declare -A log out pid_file
eval "$("$bin/sacnav-replay" paths --dir "$dir" --process learner --process heldout)"
mkdir -p "$report_dir" "$logs"
cfg=()
[[ -n $config ]] && cfg=(--config "$(cd "$(dirname "$config")" && pwd)/$(basename "$config")")
say() { printf '%s train: %s\n' "$(date +%H:%M:%S)" "$*" | tee -a "$launch_log" >&2; }

launch_pid=""
eval_pid=""
interrupted=0
# Ctrl-C (or SIGTERM) ends the training early; the final evaluation and the report follow. A
# second one ends the script.
on_signal() {
  interrupted=$((interrupted + 1))
  if (( interrupted > 1 )); then
    [[ -n $eval_pid ]] && kill -TERM "$eval_pid" 2>/dev/null
    exit 130
  fi
  say "stopping the training early; the final evaluation follows (interrupt again to skip it)"
  [[ -n $launch_pid ]] && kill -TERM "$launch_pid" 2>/dev/null
  return 0
}
trap on_signal INT TERM

say "training for $total s in $dir ($collectors collector(s) of $envs environments)"
SACNAV_BIN=$bin "$root/scripts/launch.sh" --learner --source sim --collectors "$collectors" --envs "$envs" \
  --seconds "$total" --dir "$dir" "${cfg[@]}" &
launch_pid=$!

# A held-out evaluation runs on one core at low priority beside the training, every
# total/evals seconds; progress is sampled every 10 s.
interval=$(( total / evals > 0 ? total / evals : 1 ))
start=$SECONDS next_eval=$interval next_sample=0 last_ckpt="" evals_done=0
newest_checkpoint() {
  local c newest=""
  for c in "$checkpoints"/ckpt-*; do [[ -f $c/COMPLETE ]] && newest=$c; done
  echo "$newest"
}
heldout_eval() {
  nice -n 10 "$bin/sacnav-report" heldout --dir "$dir" --split validation --episodes-per-floor "$heldout" \
    --threads 1 "${cfg[@]}" >>"${out[heldout]}" 2>>"${log[heldout]}"
}
while kill -0 "$launch_pid" 2>/dev/null; do
  sleep 1 & wait $! || true
  t=$((SECONDS - start))
  if (( t >= next_sample )) && [[ -f $status_json ]]; then
    "$bin/sacnav-report" sample --dir "$dir" 2>>"${log[heldout]}" || true
    next_sample=$((t + 10))
  fi
  if (( t >= next_eval )) && { [[ -z $eval_pid ]] || ! kill -0 "$eval_pid" 2>/dev/null; }; then
    ckpt=$(newest_checkpoint)
    if [[ -n $ckpt && $ckpt != "$last_ckpt" ]]; then
      heldout_eval &
      eval_pid=$!
      last_ckpt=$ckpt
      evals_done=$((evals_done + 1))
    fi
    next_eval=$((next_eval + interval))
  fi
done
# `wait` returns early when a signal is trapped; wait again until the launcher has exited.
launch_status=0
while true; do
  if wait "$launch_pid"; then launch_status=0; else launch_status=$?; fi
  kill -0 "$launch_pid" 2>/dev/null || break
done
launch_pid=""
[[ -n $eval_pid ]] && { wait "$eval_pid" || say "a held-out evaluation failed; see ${log[heldout]}"; }
eval_pid=""
(( launch_status == 0 )) || { say "the run failed (launch.sh exited $launch_status); see $launch_log"; exit 1; }

"$bin/sacnav-report" sample --dir "$dir"
ckpt=$(newest_checkpoint)
[[ -n $ckpt ]] || { say "the learner left no checkpoint; see ${log[learner]}"; exit 1; }
if [[ $ckpt != "$last_ckpt" ]]; then
  say "held-out evaluation of the final checkpoint"
  "$bin/sacnav-report" heldout --dir "$dir" --split validation --episodes-per-floor "$heldout" "${cfg[@]}" \
    | tee -a "${out[heldout]}"
  evals_done=$((evals_done + 1))
fi
say "final evaluation: the learned policy and the baselines on the test split"
"$bin/sacnav-report" final --dir "$dir" --split test --episodes-per-floor "$final" "${cfg[@]}"
"$bin/sacnav-report" build --dir "$dir"
say "$evals_done held-out evaluations; the report: $report_index"
