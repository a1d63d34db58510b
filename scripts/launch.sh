#!/usr/bin/env bash
# Starts a sacnav run: one replay, N collectors and optionally the learner, supervised.
#
#   scripts/launch.sh [--collectors N] [--seconds S] [--source synthetic|sim] [--dir DIR]
#                     [--config FILE] [--rate HZ] [--envs E] [--learner] [--policy P]
#                     [--listen tcp/ADDR:PORT | --remote-collectors tcp/HOST:PORT [--first-id F]]
#                     [--run NAME]
#
# Runs for S seconds (0: until Ctrl-C / SIGTERM), restarts any process that dies (and logs
# it), prints a status line every second, and on exit stops the collectors, the learner (which
# checkpoints), then the replay (which commits what it holds), and removes the run's
# shared-memory leftovers. A restarted replay recovers every committed unroll; meanwhile the
# collectors wait (their frames are re-sent, not dropped) and the learner trains on what is
# stored. A process that dies within 5 s of its start 5 times in a row (not counting SIGKILL
# and SIGTERM from outside) is crash-looping: the run stops, its log's last lines are printed,
# and the exit status is 1, as it is when the run stored no frame. The run directory keeps the
# shards (or a `shards` symlink to /dev/shm), logs/, learner/ (metrics and checkpoints), the
# pid of every process while it runs (pids/), and the replay's status files.
#
# Across machines: `--listen` also runs `sacnav-bridge import` next to the replay, so that
# collector machines can feed it; `--remote-collectors` runs, on a collector machine, only the
# collectors and `sacnav-bridge export`, which carries their frames to the import at that
# address and the learner's weights back (no replay, no learner there). Both sides need the
# same config (its [layout] at least) and the same --run name.
set -euo pipefail

usage() {
  sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'
  cat <<'TXT'

Options:
  --collectors N   collector processes (default 3)
  --seconds S      run time in seconds, 0 = until interrupted (default 0)
  --source NAME    frame source of the collectors: synthetic or sim (default synthetic)
  --dir DIR        run directory (default runs/latest)
  --config FILE    TOML config for every process (default: built-in defaults)
  --rate HZ        steps per second per collector, 0 = as fast as possible (default 0)
  --envs E         with --source sim: environments each collector steps together, their
                   views rendered in one pass (default 1); collector i publishes as ids
                   i*E .. i*E+E-1
  --learner        also run the SAC learner on the replay (restarted with --resume if it
                   dies; SIGTERM makes it checkpoint); with --source sim the collectors act
                   with its published weights
  --policy P       policy of sim collectors: random, roomba or learned (default: learned
                   with --learner, else random)
  --listen EP      also run the bridge's import on endpoint EP (tcp/ADDR:PORT, e.g.
                   tcp/0.0.0.0:7447) for collectors on other machines; --collectors may be 0
  --remote-collectors EP
                   a collector machine: run the collectors and the bridge's export to the
                   import at EP (tcp/HOST:PORT); with --policy learned they act with the
                   weights of the learner on the replay's machine
  --first-id F     with --remote-collectors: the first collector id of this machine; its
                   collectors use ids F .. F+N*E-1, which no other machine may use (default 1000)
  --run NAME       the run's name on the network, the same on both sides (default sacnav)
  -h, --help       this text

Environment: SACNAV_BIN, a directory with prebuilt sacnav binaries (default: build
target/release with cargo).
TXT
}

collectors=3 seconds=0 source=synthetic dir=runs/latest config="" rate=0 envs=1 with_learner=0 policy=""
listen="" remote="" first_id=1000 run_name=sacnav
while [[ $# -gt 0 ]]; do
  case "$1" in
    --collectors) collectors=${2:?--collectors needs a value}; shift 2 ;;
    --seconds) seconds=${2:?--seconds needs a value}; shift 2 ;;
    --source) source=${2:?--source needs a value}; shift 2 ;;
    --dir) dir=${2:?--dir needs a value}; shift 2 ;;
    --config) config=${2:?--config needs a value}; shift 2 ;;
    --rate) rate=${2:?--rate needs a value}; shift 2 ;;
    --envs) envs=${2:?--envs needs a value}; shift 2 ;;
    --learner) with_learner=1; shift ;;
    --policy) policy=${2:?--policy needs a value}; shift 2 ;;
    --listen) listen=${2:?--listen needs a value}; shift 2 ;;
    --remote-collectors) remote=${2:?--remote-collectors needs a value}; shift 2 ;;
    --first-id) first_id=${2:?--first-id needs a value}; shift 2 ;;
    --run) run_name=${2:?--run needs a value}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "launch.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ -z $listen || -z $remote ]] || { echo "launch.sh: --listen (the replay's machine) and --remote-collectors (a collector machine) exclude each other" >&2; exit 2; }
[[ $first_id =~ ^[0-9]+$ ]] || { echo "launch.sh: --first-id must be a whole number, got '$first_id'" >&2; exit 2; }
min_collectors=1
[[ -n $listen ]] && min_collectors=0
[[ $collectors =~ ^[0-9]+$ && $collectors -ge $min_collectors ]] || { echo "launch.sh: --collectors must be an integer of at least $min_collectors, got '$collectors'" >&2; exit 2; }
[[ $envs =~ ^[0-9]+$ && $envs -ge 1 ]] || { echo "launch.sh: --envs must be a positive integer, got '$envs'" >&2; exit 2; }
[[ $envs -eq 1 || $source == sim ]] || { echo "launch.sh: --envs $envs needs --source sim" >&2; exit 2; }
[[ -z $policy ]] && { if (( with_learner )); then policy=learned; else policy=random; fi; }
[[ $policy =~ ^(random|roomba|learned)$ ]] || { echo "launch.sh: --policy must be random, roomba or learned, got '$policy'" >&2; exit 2; }
[[ -z $remote || $with_learner -eq 0 ]] || { echo "launch.sh: --learner runs on the replay's machine, not with --remote-collectors" >&2; exit 2; }
[[ $policy != learned || $with_learner -eq 1 || -n $remote ]] || { echo "launch.sh: --policy learned needs --learner (or --remote-collectors, to act with a remote learner's weights)" >&2; exit 2; }
policy_args=()
[[ $source == sim ]] && policy_args=(--policy "$policy")
[[ $seconds =~ ^[0-9]+$ ]] || { echo "launch.sh: --seconds must be a whole number of seconds, got '$seconds'" >&2; exit 2; }
[[ -z $config || -f $config ]] || { echo "launch.sh: config file '$config' does not exist" >&2; exit 2; }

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

mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
# Every path of the run directory, from the one place that names them (RunDir).
names=(replay learner bridge)
for ((i = 0; i < collectors; i++)); do names+=("collector-$i"); done
declare -A log out pid_file
process_args=()
for name in "${names[@]}"; do process_args+=(--process "$name"); done
paths=$("$bin/sacnav-replay" paths --dir "$dir" "${process_args[@]}") || exit 1
eval "$paths"
mkdir -p "$logs" "$pids"
cfg=()
[[ -n $config ]] && cfg=(--config "$(cd "$(dirname "$config")" && pwd)/$(basename "$config")")
log() { printf '%s launch: %s\n' "$(date +%H:%M:%S)" "$*" | tee -a "$launch_log" >&2; }

declare -a cpid
# Collector ids: 0.. on the replay's machine, --first-id.. on a collector machine.
id_base=0
[[ -n $remote ]] && id_base=$first_id
restarts=0
stop=0
# Crash-loop detection: start time and deaths in a row soon after the start, by process name.
quick_s=5 quick_limit=5
declare -A started quick_deaths
trap 'stop=1' INT TERM

start_collector() {
  local i=$1
  # setsid: a terminal's Ctrl-C reaches only this script, which stops everything in order.
  setsid "$bin/sacnav-collector" --source "$source" --dir "$dir" --id "$((id_base + i * envs))" --envs "$envs" --rate "$rate" "${policy_args[@]}" "${cfg[@]}" \
    >>"${log[collector-$i]}" 2>&1 &
  cpid[$i]=$!
  started[collector-$i]=$SECONDS
  echo "${cpid[$i]}" >"${pid_file[collector-$i]}"
}

lpid=""
start_learner() {
  setsid "$bin/sacnav-learner" run --resume --dir "$dir" "${cfg[@]}" \
    >>"${out[learner]}" 2>>"${log[learner]}" &
  lpid=$!
  started[learner]=$SECONDS
  echo "$lpid" >"${pid_file[learner]}"
}

# died NAME CODE: counts a death of NAME with exit code CODE; true when NAME is crash-looping
# (quick_limit deaths in a row, each within quick_s seconds of its start). A kill from outside
# (SIGKILL 137, SIGTERM 143) is not a crash and starts the count again.
died() {
  local name=$1 code=$2
  if (( code == 137 || code == 143 || SECONDS - ${started[$name]:-0} >= quick_s )); then
    quick_deaths[$name]=0
  else
    quick_deaths[$name]=$(( ${quick_deaths[$name]:-0} + 1 ))
  fi
  (( quick_deaths[$name] >= quick_limit ))
}

# crash_loop NAME LOG: reports that NAME keeps dying at start-up, with its log's last error
# lines (or its last lines when none says error).
crash_loop() {
  local lines
  lines=$(grep -a -E '(^|[[:space:]])([Ee]rror|ERROR)(:|\[)|panicked at' "$2" | tail -n 20 | awk '!seen[$0]++' | tail -n 3)
  [[ -n $lines ]] || lines=$(tail -n 8 "$2")
  log "$1 died $quick_limit times in a row within ${quick_s}s of its start; stopping the run. From its log ($2):"
  sed 's/^/    /' <<<"$lines" | tee -a "$launch_log" >&2
  status=1
}

# The learner's newest metrics line, shortened for the status line.
learner_status() {
  local m
  m=$(tail -n 1 "$metrics_file" 2>/dev/null) || { echo "learner: waiting"; return; }
  [[ -n $m ]] || { echo "learner: waiting"; return; }
  local u ups wait
  u=$(grep -o '"updates":[0-9]*' <<<"$m" | cut -d: -f2)
  ups=$(grep -o '"updates_per_s":[0-9.e+-]*' <<<"$m" | cut -d: -f2)
  wait=$(grep -o '"wait_fraction":[0-9.e+-]*' <<<"$m" | cut -d: -f2)
  printf 'learner: %s updates, %.2f/s, waiting %.0f %%' "${u:-0}" "${ups:-0}" "$(awk "BEGIN{print 100*${wait:-0}}")"
}

# The newest held-out evaluation (scripts/train.sh writes them), if any.
heldout_status() {
  local m
  m=$(tail -n 1 "$heldout_file" 2>/dev/null) || return 0
  [[ -n $m ]] || return 0
  local sr spl u
  sr=$(grep -o '"sr":[0-9.e+-]*' <<<"$m" | head -n 1 | cut -d: -f2)
  spl=$(grep -o '"spl":[0-9.e+-]*' <<<"$m" | head -n 1 | cut -d: -f2)
  u=$(grep -o '"updates":[0-9]*' <<<"$m" | head -n 1 | cut -d: -f2)
  printf ' | held-out SR %.2f SPL %.2f (update %s)' "${sr:-0}" "${spl:-0}" "${u:-0}"
}

alive() { kill -0 "$1" 2>/dev/null; }

stop_pid() {  # stop_pid PID GRACE_SECONDS
  local pid=$1 grace=$2 waited=0
  alive "$pid" || { wait "$pid" 2>/dev/null || true; return; }
  kill -TERM "$pid" 2>/dev/null || true
  while alive "$pid" && (( waited < grace * 10 )); do sleep 0.1; waited=$((waited + 1)); done
  if alive "$pid"; then log "pid $pid ignored SIGTERM for ${grace}s; killing it"; kill -KILL "$pid" 2>/dev/null || true; fi
  wait "$pid" 2>/dev/null || true
}

# The bridge: the import next to the replay (--listen), or the export on a collector machine.
bpid=""
start_bridge() {
  if [[ -n $listen ]]; then
    setsid "$bin/sacnav-bridge" import --dir "$dir" --listen "$listen" --run "$run_name" "${cfg[@]}" \
      2>>"${log[bridge]}" &
  else
    setsid "$bin/sacnav-bridge" export --dir "$dir" --connect "$remote" --run "$run_name" \
      --ids "$id_base..$((id_base + collectors * envs))" "${cfg[@]}" 2>>"${log[bridge]}" &
  fi
  bpid=$!
  started[bridge]=$SECONDS
  echo "$bpid" >"${pid_file[bridge]}"
}
bridged() { [[ -n $listen || -n $remote ]]; }

# A collector machine's status line: what its export has passed on.
export_status() {
  local m
  m=$(cat "$bridge_export_json" 2>/dev/null) || { echo "export: starting"; return; }
  local state frames fps connected wv
  state=$(grep -o '"state":"[a-z]*"' <<<"$m" | cut -d'"' -f4)
  frames=$(grep -o '"frames":[0-9]*' <<<"$m" | head -n 1 | cut -d: -f2)
  fps=$(grep -o '"frames_per_s":[0-9.e+-]*' <<<"$m" | cut -d: -f2)
  connected=$(grep -o '"connected":[a-z]*' <<<"$m" | cut -d: -f2)
  wv=$(grep -o '"weights_version":[0-9a-z]*' <<<"$m" | cut -d: -f2)
  printf 'export %s: %s frames, %.0f frames/s, import connected %s, weights %s' \
    "${state:-?}" "${frames:-0}" "${fps:-0}" "${connected:-false}" "${wv:-none}"
}

rpid=""
start_replay() {
  setsid "$bin/sacnav-replay" run --dir "$dir" "${cfg[@]}" 2>>"${log[replay]}" &
  rpid=$!
  started[replay]=$SECONDS
  echo "$rpid" >"${pid_file[replay]}"
}

if [[ -n $remote ]]; then
  rm -f "$bridge_export_json"
  start_bridge
  log "bridge export running (pid $bpid): collector ids $id_base..$((id_base + collectors * envs)) to $remote (run $run_name)"
else
  rm -f "$status_json"
  start_replay
  for _ in $(seq 600); do
    [[ -f $status_json ]] && break
    alive "$rpid" || break
    sleep 0.1
  done
  if ! alive "$rpid" || [[ ! -f $status_json ]]; then
    log "the replay did not start; its log (${log[replay]}) ends with:"
    tail -n 5 "${log[replay]}" >&2 || true
    stop_pid "$rpid" 5
    rm -f "${pid_file[replay]}"
    exit 1
  fi
  log "replay running (pid $rpid) in $dir"
  if [[ -n $listen ]]; then
    start_bridge
    log "bridge import running (pid $bpid) on $listen (run $run_name)"
  fi
fi
(( with_learner )) && { start_learner; log "learner running (pid $lpid)"; }
for ((i = 0; i < collectors; i++)); do start_collector "$i"; done
log "$collectors collectors started (source $source, $envs environment(s) each)"

start=$SECONDS
status=0
while (( stop == 0 )); do
  # The waits' stderr is dropped: bash's own "PID Killed …" notice of a child killed from
  # outside would otherwise go to the terminal; the launcher logs each death itself.
  sleep 1 & wait $! 2>/dev/null || true
  (( stop == 0 )) || break
  if [[ -z $remote ]] && ! alive "$rpid"; then
    wait "$rpid" 2>/dev/null && code=0 || code=$?
    if died replay "$code"; then crash_loop "the replay" "${log[replay]}"; break; fi
    restarts=$((restarts + 1))
    log "the replay (pid $rpid) died (exit code $code); restarting it: it recovers every committed unroll"
    start_replay
  fi
  for ((i = 0; i < collectors; i++)); do
    if ! alive "${cpid[$i]}"; then
      wait "${cpid[$i]}" 2>/dev/null && code=0 || code=$?
      if died "collector-$i" "$code"; then crash_loop "collector $i" "${log[collector-$i]}"; break 2; fi
      restarts=$((restarts + 1))
      log "collector $i (pid ${cpid[$i]}) died (exit code $code); restarting it"
      start_collector "$i"
    fi
  done
  if (( with_learner )) && ! alive "$lpid"; then
    wait "$lpid" 2>/dev/null && code=0 || code=$?
    if died learner "$code"; then crash_loop "the learner" "${log[learner]}"; break; fi
    restarts=$((restarts + 1))
    log "the learner (pid $lpid) died (exit code $code); restarting it from its newest checkpoint"
    start_learner
  fi
  if bridged && ! alive "$bpid"; then
    wait "$bpid" 2>/dev/null && code=0 || code=$?
    if (( code == 2 )); then
      log "the import refused this machine's collector ids; from the bridge's log (${log[bridge]}):"
      tail -n 3 "${log[bridge]}" | sed 's/^/    /' | tee -a "$launch_log" >&2
      status=1
      break
    fi
    if died bridge "$code"; then crash_loop "the bridge" "${log[bridge]}"; break; fi
    restarts=$((restarts + 1))
    log "the bridge (pid $bpid) died (exit code $code); restarting it"
    start_bridge
  fi
  if [[ -n $remote ]]; then
    line=$(export_status)
  else
    line=$(cat "$status_txt" 2>/dev/null || echo "no status yet")
  fi
  extra=""
  (( with_learner )) && extra=" | $(learner_status)$(heldout_status)"
  printf '[%4ds] %s%s | restarts %d\n' "$((SECONDS - start))" "${line%$'\n'}" "$extra" "$restarts"
  if (( seconds > 0 && SECONDS - start >= seconds )); then break; fi
done

log "stopping"
for ((i = 0; i < collectors; i++)); do stop_pid "${cpid[$i]}" 10; rm -f "${pid_file[collector-$i]}"; done
if (( with_learner )); then stop_pid "$lpid" 60; rm -f "${pid_file[learner]}"; fi
if bridged; then stop_pid "$bpid" 10; rm -f "${pid_file[bridge]}"; fi
if [[ -n $remote ]]; then
  "$bin/sacnav-replay" clean --keep-shards --dir "$dir" || status=1
  log "final: $(export_status) | restarts $restarts"
  sent=$(grep -o '"frames":[0-9]*' "$bridge_export_json" 2>/dev/null | head -n 1 | cut -d: -f2)
  if [[ ${sent:-0} == 0 ]]; then
    log "the export passed on no frame; see the logs in $logs"
    status=1
  fi
  exit "$status"
fi
stop_pid "$rpid" 30
rm -f "${pid_file[replay]}"
"$bin/sacnav-replay" clean --keep-shards --dir "$dir" || status=1
log "final: $(cat "$status_txt" 2>/dev/null || echo 'no status') | restarts $restarts"
# What the store holds (a restarted replay counts only the frames it took itself).
stored=$(grep -o '"live_frames":[0-9]*' "$status_json" 2>/dev/null | head -n 1 | cut -d: -f2)
if [[ ${stored:-0} == 0 ]]; then
  log "the run stored no frame; see the collectors' logs in $logs"
  status=1
fi
log "check the run with: $bin/sacnav-replay verify --dir $dir"
exit "$status"
