#!/usr/bin/env bash
# A soak of the learning loop under faults: scripts/launch.sh runs the replay, the learner and
# sim collectors acting with the learner's weights, while this script SIGKILLs a collector
# every few seconds, the replay every few minutes and the learner every few minutes.
#
#   scripts/soak.sh --minutes M [--dir DIR] [--config FILE] [--collectors N] [--envs E]
#                   [--collector-every S] [--replay-every S] [--learner-every S]
#
# Collector 0 is never killed (it is the long-lived collector whose memory is watched); the
# others are the victims. A learner kill waits until the learner has written a checkpoint
# since it last started, so that each kill is followed by a resume; the last minute has no
# kills. At the end the run is stopped and checked:
#   - `sacnav-replay verify` finds no bad frame and no other problem;
#   - the learner resumed from a checkpoint after every kill, each resume from at least as
#     many updates as the one before, and it ended with more updates than it last resumed from;
#   - no process leaks: the resident memory (VmRSS) of every replay, learner and collector-0
#     process grew by less than 10 % between its first sample at or after minute 5 (a quarter
#     of the run, if that is sooner) and at least a minute of its age, and its last sample
#     (every 5 s) at least a minute later, and so did its anonymous memory (RssAnon, which
#     leaves out the store's shared pages), unless by less than 1 MiB; a process killed sooner
#     is not judged. Their memory at minute 5 and at the end is reported;
#   - after `sacnav-replay clean` nothing of the run is left in /dev/shm.
# The figures (kills of each kind, restarts, frames, bad frames, memory at both moments, the
# checks) go to DIR/soak.json and to standard output; the exit status is 1 if a check failed.
set -euo pipefail

usage() {
  awk 'NR > 1 && /^#/ {sub(/^# ?/, ""); print; next} NR > 1 {exit}' "$0"
  cat <<'TXT'

Options:
  --minutes M          soak length in minutes (required)
  --dir DIR            run directory, new or empty (default runs/soak)
  --config FILE        TOML config for every process (default: built-in defaults)
  --collectors N       collector processes, at least 2 (default 2)
  --envs E             environments each collector steps (default 2)
  --collector-every S  seconds between collector kills (default 8)
  --replay-every S     seconds between replay kills, the first after half of it (default 240)
  --learner-every S    seconds between learner kills (default 240)
  -h, --help           this text

Environment: SACNAV_BIN, a directory with prebuilt sacnav binaries (default: build
target/release with cargo).
TXT
}

minutes="" dir=runs/soak config="" collectors=2 envs=2 every_collector=8 every_replay=240 every_learner=240
while [[ $# -gt 0 ]]; do
  case "$1" in
    --minutes) minutes=${2:?--minutes needs a value}; shift 2 ;;
    --dir) dir=${2:?--dir needs a value}; shift 2 ;;
    --config) config=${2:?--config needs a value}; shift 2 ;;
    --collectors) collectors=${2:?--collectors needs a value}; shift 2 ;;
    --envs) envs=${2:?--envs needs a value}; shift 2 ;;
    --collector-every) every_collector=${2:?--collector-every needs a value}; shift 2 ;;
    --replay-every) every_replay=${2:?--replay-every needs a value}; shift 2 ;;
    --learner-every) every_learner=${2:?--learner-every needs a value}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "soak.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ -n $minutes ]] || { echo "soak.sh: --minutes M is required (see --help)" >&2; exit 2; }
for pair in "minutes:$minutes" "envs:$envs" "collector-every:$every_collector" \
  "replay-every:$every_replay" "learner-every:$every_learner"; do
  [[ ${pair#*:} =~ ^[0-9]+$ && ${pair#*:} -ge 1 ]] ||
    { echo "soak.sh: --${pair%%:*} must be a positive whole number, got '${pair#*:}'" >&2; exit 2; }
done
[[ $collectors =~ ^[0-9]+$ && $collectors -ge 2 ]] ||
  { echo "soak.sh: --collectors must be at least 2 (collector 0 is never killed), got '$collectors'" >&2; exit 2; }
[[ -z $config || -f $config ]] || { echo "soak.sh: config file '$config' does not exist" >&2; exit 2; }

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=env.sh
source "$root/scripts/env.sh"
if [[ -z ${SACNAV_BIN:-} ]]; then
  (cd "$root" && cargo build --release --bins --quiet)
  SACNAV_BIN=${CARGO_TARGET_DIR:-$root/target}/release
fi
export SACNAV_BIN
bin=$SACNAV_BIN

if [[ -e $dir ]] && [[ -n $(ls -A "$dir") ]]; then
  echo "soak.sh: $dir is not empty; remove it (sacnav-replay clean --dir $dir; rm -r $dir) or pick another --dir" >&2
  exit 2
fi
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
names=(replay learner launcher)
for ((i = 0; i < collectors; i++)); do names+=("collector-$i"); done
declare -A log out pid_file
process_args=()
for name in "${names[@]}"; do process_args+=(--process "$name"); done
paths=$("$bin/sacnav-replay" paths --dir "$dir" "${process_args[@]}") || exit 1
eval "$paths"
mkdir -p "$logs"
cfg=()
[[ -n $config ]] && cfg=(--config "$config")
say() { printf '%s soak: %s\n' "$(date +%H:%M:%S)" "$*" >&2; }

total=$((minutes * 60))
memory_at=$(( total / 4 < 300 ? total / 4 : 300 ))
settle=$(( total / 10 < 60 ? total / 10 : 60 ))
watched=(replay learner collector-0)

# memory NAME: "rss_kib anon_kib" of NAME's current process, or "0 0".
memory() {
  local pid
  pid=$(cat "${pid_file[$1]}" 2>/dev/null) || { echo "0 0"; return; }
  awk '/^VmRSS:/{r=$2} /^RssAnon:/{a=$2} END{print (r ? r : 0), (a ? a : 0)}' \
    <"/proc/$pid/status" 2>/dev/null || echo "0 0"
}

# kill_one NAME: SIGKILLs NAME's current process; true if there was one.
kill_one() {
  local pid
  pid=$(cat "${pid_file[$1]}" 2>/dev/null) || return 1
  kill -KILL "$pid" 2>/dev/null
}

# The update count of the newest complete checkpoint (0: none).
newest_checkpoint() {
  local newest=0 c n
  for c in "$checkpoints"/ckpt-*/COMPLETE; do
    [[ -f $c ]] || continue
    n=$(basename "$(dirname "$c")")
    n=$((10#${n#ckpt-}))
    (( n > newest )) && newest=$n
  done
  echo "$newest"
}

# The update count of the learner's latest start: its last resume, or 0 when it started fresh.
last_start() {
  local line
  line=$(grep -a -E 'learner: (resumed from|no complete checkpoint)' "${log[learner]}" 2>/dev/null | tail -n 1)
  [[ $line =~ \(([0-9]+)\ updates\) ]] && echo "${BASH_REMATCH[1]}" || echo 0
}

say "launching in $dir for $minutes min: a collector killed every ${every_collector}s, the replay every ${every_replay}s, the learner every ${every_learner}s"
bash "$root/scripts/launch.sh" --learner --source sim --collectors "$collectors" --envs "$envs" \
  --dir "$dir" "${cfg[@]}" >"${out[launcher]}" 2>&1 &
launcher=$!
shm_dir=""
kills_collector=0 kills_replay=0 kills_learner=0
next_collector=$every_collector next_replay=$((every_replay / 2)) next_learner=$every_learner
mem_start=() mem_end=()
# Per watched process: its pid, when it was first seen, its baseline sample (time, RSS, anon)
# and its latest sample; judged instances go to `instances` as JSON.
declare -A inst_pid inst_born inst_base inst_last
instances=() leaked=0
# judge NAME: records NAME's current process if it was sampled over at least a minute.
judge() {
  local name=$1 bt br ba lt lr la
  [[ -n ${inst_base[$name]:-} && -n ${inst_last[$name]:-} ]] || return 0
  read -r bt br ba <<<"${inst_base[$name]}"
  read -r lt lr la <<<"${inst_last[$name]}"
  (( lt - bt >= 60 )) || return 0
  instances+=("{\"process\":\"$name\",\"pid\":${inst_pid[$name]},\"from_s\":$bt,\"to_s\":$lt,\"rss_kib\":[$br,$lr],\"anon_kib\":[$ba,$la]}")
  # Resident memory must grow less than 10 %; anonymous memory too, unless by under 1 MiB
  # (allocator noise in the replay's heap of a few MiB).
  if (( br == 0 || lr * 10 >= br * 11 )) || (( la * 10 >= ba * 11 && la - ba >= 1024 )); then
    leaked=1
    say "$name (pid ${inst_pid[$name]}) grew from $br to $lr KiB resident ($ba to $la KiB anonymous) between ${bt}s and ${lt}s"
  fi
}
# sample NAME T: takes NAME's memory at soak time T into its process's record.
sample() {
  local name=$1 t=$2 pid r a
  pid=$(cat "${pid_file[$name]}" 2>/dev/null) || return 0
  if [[ $pid != "${inst_pid[$name]:-}" ]]; then
    judge "$name"
    inst_pid[$name]=$pid inst_born[$name]=$t inst_base[$name]="" inst_last[$name]=""
  fi
  read -r r a <<<"$(memory "$name")"
  (( a > 0 )) || return 0
  if [[ -z ${inst_base[$name]} ]] && (( t >= memory_at && t - inst_born[$name] >= 60 )); then
    inst_base[$name]="$t $r $a"
  fi
  [[ -n ${inst_base[$name]} ]] && inst_last[$name]="$t $r $a"
  return 0
}
start=$SECONDS
failed_early=""
while (( SECONDS - start < total )); do
  sleep 1
  t=$((SECONDS - start))
  (( t < total )) || break
  if ! kill -0 "$launcher" 2>/dev/null; then
    failed_early="the launcher exited after ${t}s"
    break
  fi
  [[ -z $shm_dir && -L $shards ]] && shm_dir=$(readlink -f "$shards")
  # The last minute (a tenth of a short soak) has no kills: the run settles, the learner
  # resumes after its last kill, and what is checked at the end is a running pipeline.
  never=$((2 * total + 1))
  (( t < total - settle )) || next_collector=$never next_replay=$never next_learner=$never
  if (( t >= next_collector )); then
    victim=$((1 + RANDOM % (collectors - 1)))
    kill_one "collector-$victim" && kills_collector=$((kills_collector + 1))
    next_collector=$((t + every_collector))
  fi
  if (( t >= next_replay )); then
    kill_one replay && { kills_replay=$((kills_replay + 1)); say "killed the replay (${t}s)"; }
    next_replay=$((t + every_replay))
  fi
  # A learner kill waits for a checkpoint written since the learner's latest start.
  if (( t >= next_learner )) && (( $(newest_checkpoint) > $(last_start) )); then
    kill_one learner && { kills_learner=$((kills_learner + 1)); say "killed the learner (${t}s, newest checkpoint at $(newest_checkpoint) updates)"; }
    next_learner=$((t + every_learner))
  fi
  if (( t % 5 == 0 )); then
    for name in "${watched[@]}"; do sample "$name" "$t"; done
  fi
  if (( ${#mem_start[@]} == 0 && t >= memory_at )); then
    for name in "${watched[@]}"; do mem_start+=("$(memory "$name")"); done
    say "memory at ${t}s taken (RSS, RssAnon KiB): ${mem_start[*]}"
  fi
  if (( t % 30 == 0 )); then
    say "${t}s: kills collector $kills_collector replay $kills_replay learner $kills_learner | $(tail -n 1 "${out[launcher]}" 2>/dev/null)"
  fi
done
for name in "${watched[@]}"; do
  mem_end+=("$(memory "$name")")
  sample "$name" "$((SECONDS - start))"
  judge "$name"
done
(( ${#mem_start[@]} )) || mem_start=("${mem_end[@]}")

say "stopping"
kill -TERM "$launcher" 2>/dev/null || true
launch_status=0
wait "$launcher" || launch_status=$?

verify_json=$("$bin/sacnav-replay" verify --dir "$dir") && verify_ok=1 || verify_ok=0
field() { grep -o "\"$1\":[0-9]*" <<<"$2" | head -n 1 | cut -d: -f2; }
frames=$(field frames "$verify_json") bad_frames=$(field bad_frames "$verify_json")
restarts=$(grep -a -o 'restarts [0-9]*' "$launch_log" | tail -n 1 | cut -d' ' -f2)
replay_restarts=$(grep -a -c 'the replay (pid' "$launch_log" || true)
mapfile -t resumes < <(grep -a -o 'learner: resumed from .* ([0-9]* updates)' "${log[learner]}" |
  grep -o '([0-9]* updates)' | tr -dc '0-9\n')
last_resume=0
(( ${#resumes[@]} )) && last_resume=${resumes[${#resumes[@]} - 1]}
final_updates=$(grep -a -o '"updates":[0-9]*' "$metrics_file" 2>/dev/null | tail -n 1 | cut -d: -f2)

checks=() failures=()
check() {  # check NAME STATUS (0: passed)
  if [[ $2 == 0 ]]; then checks+=("\"$1\":true"); else checks+=("\"$1\":false"); failures+=("$1"); fi
}
[[ -z $failed_early ]] && s=0 || s=1; check ran_to_the_end $s
[[ $launch_status == 0 ]] && s=0 || s=1; check launcher_succeeded $s
[[ $verify_ok == 1 && ${bad_frames:-1} == 0 ]] && s=0 || s=1; check verify_clean $s
(( replay_restarts >= kills_replay )) && s=0 || s=1; check replay_restarted_each_time $s
s=0
for ((i = 1; i < ${#resumes[@]}; i++)); do (( resumes[i] >= resumes[i - 1] )) || s=1; done
(( ${#resumes[@]} >= kills_learner && ${final_updates:-0} > last_resume )) || s=1
check learner_resumed_and_grew $s
memory_json=()
for i in "${!watched[@]}"; do
  read -r r0 a0 <<<"${mem_start[$i]}"
  read -r r1 a1 <<<"${mem_end[$i]}"
  memory_json+=("\"${watched[$i]}\":{\"rss_kib\":[$r0,$r1],\"anon_kib\":[$a0,$a1]}")
done
# At least collector 0, which lives throughout, must have been judged.
(( ${#instances[@]} > 0 )) || leaked=1
check no_process_grew_10_percent $leaked
"$bin/sacnav-replay" clean --dir "$dir" || true
left=$("$bin/sacnav-replay" leftovers --dir "$dir" | wc -l || true)
[[ $left == 0 && ( -z $shm_dir || ! -e $shm_dir ) ]] && s=0 || s=1; check nothing_left_in_dev_shm $s

join() { local IFS=,; echo "$*"; }
json="{\"minutes\":$minutes,\"kills\":{\"collector\":$kills_collector,\"replay\":$kills_replay,\"learner\":$kills_learner},"
json+="\"restarts\":${restarts:-0},\"replay_restarts\":$replay_restarts,"
json+="\"learner_resumes\":[$(join "${resumes[@]}")],\"learner_updates\":${final_updates:-0},"
json+="\"frames\":${frames:-0},\"bad_frames\":${bad_frames:-null},"
json+="\"memory_from_s\":$memory_at,\"memory\":{$(join "${memory_json[@]}")},"
json+="\"processes_judged\":[$(join "${instances[@]}")],"
json+="\"checks\":{$(join "${checks[@]}")},\"passed\":$([[ ${#failures[@]} == 0 ]] && echo true || echo false)}"
echo "$json" | tee "$soak_json"
if (( ${#failures[@]} )); then
  say "FAILED: ${failures[*]}${failed_early:+ ($failed_early)}; see $logs"
  exit 1
fi
say "passed; the figures are in $soak_json"
