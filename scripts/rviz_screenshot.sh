#!/usr/bin/env bash
# A screenshot of what rviz shows: starts Xvfb on a free display, a ROS master if none is reachable, helix_rod_node
# (helix_rod.launch rviz:=false) with a known load, optionally plays a load sweep, runs
# rviz -d rviz/helix_rod.rviz, waits until rviz has subscribed to the markers and the picture is still, and writes
# `import -window root` to a PNG. Every process it started is stopped on exit, also on failure or Ctrl-C.
# With --demo the scene is the demo's instead (launch/demo.launch rviz:=false loops:=1, both rods, labels, frames,
# rviz/demo.rviz): its sweep is played once (the part start_fraction:= to end_fraction:=), then rviz shows the
# last load. With --scene FILE.launch --ready TEXT the scene is that launch file of helix_rod's (rviz:=false and
# the launch arguments), and the picture is taken once its log shows TEXT (e.g. the manipulation demo's
# "[stage] plan" with stop_after:=plan, scripts/manipulation_strip.sh).
#
# Usage: scripts/rviz_screenshot.sh [options] OUT.png [launch_arg:=value ...]
#   The launch arguments go to helix_rod.launch, e.g. publish_tube:=false 'tube_color:=...' (see README), or with
#   --demo to demo.launch, e.g. end_fraction:=0.5 steps:=20 rods:=cable.
#   Without initial_force:= the load is F = [0, 0, 4.75] N, M = [6, 0, 0] N m (not with --demo).
# Options:
#   --demo               the demo's scene (see above); default rviz config rviz/demo.rviz
#   --scene FILE.launch  a launch file of helix_rod as the scene (with --ready; give --rviz-config)
#   --ready TEXT         the line of the scene's log (fixed text) after which the picture is taken
#   --use-running-node   do not start helix_rod_node: show the one already on the master
#   --sweep F0 F1 STEPS  before the screenshot, play one sweep of scripts/load_sweep.py (force along +z from F0 to
#                        F1 N in STEPS loads at 20 Hz, torque --sweep-torque); the node keeps the last load
#   --sweep-torque '[x, y, z]'   torque of the sweep, N m (default the demo's [6.0, 0.0, 0.0])
#   --crop FILE          also write the 3D view alone (needs python3-pil)
#   --size WxH           screen and rviz window size (default: the rviz config's window, else 1024x768)
#   --rviz-config FILE   default rviz/helix_rod.rviz
#   --timeout S          longest wait for rviz to subscribe and the picture to settle (default 90)
#   --settle S           seconds the picture must stay unchanged (default 2)
#   --keep-logs DIR      keep the logs of Xvfb, master, node and rviz in DIR (default: a temporary folder that
#                        is removed, or printed on failure)
# Needs: xvfb, rviz, imagemagick (import), a built workspace sourced (roslaunch finds helix_rod).
# Exit status: 0 on success, 1 on failure (what went wrong is printed), 2 on bad usage.
set -euo pipefail
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"

SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
use_running=0
demo=0
scene=""
ready=""
sweep=()
sweep_torque="[6.0, 0.0, 0.0]"
crop=""
size=""
rviz_config=""
timeout=90
settle=2
keep_logs=""
out=""
launch_args=()

usage() { sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//' >&2; exit 2; }
log() { echo "[rviz_screenshot] $*" >&2; }

while [ $# -gt 0 ]; do
  case "$1" in
    --use-running-node) use_running=1 ;;
    --demo) demo=1 ;;
    --scene) [ $# -ge 2 ] || usage; scene="$2"; shift ;;
    --ready) [ $# -ge 2 ] || usage; ready="$2"; shift ;;
    --sweep) [ $# -ge 4 ] || usage; sweep=("$2" "$3" "$4"); shift 3 ;;
    --sweep-torque) [ $# -ge 2 ] || usage; sweep_torque="$2"; shift ;;
    --crop) [ $# -ge 2 ] || usage; crop="$2"; shift ;;
    --size) [ $# -ge 2 ] || usage; size="$2"; shift ;;
    --rviz-config) [ $# -ge 2 ] || usage; rviz_config="$2"; shift ;;
    --timeout) [ $# -ge 2 ] || usage; timeout="$2"; shift ;;
    --settle) [ $# -ge 2 ] || usage; settle="$2"; shift ;;
    --keep-logs) [ $# -ge 2 ] || usage; keep_logs="$2"; shift ;;
    -h|--help) usage ;;
    *:=*) launch_args+=("$1") ;;
    -*) log "unknown option $1"; usage ;;
    *) [ -z "$out" ] || usage; out="$1" ;;
  esac
  shift
done
[ -n "$out" ] || usage
if [ -z "$rviz_config" ]; then
  if [ $demo -eq 1 ]; then rviz_config="$SRC/rviz/demo.rviz"; else rviz_config="$SRC/rviz/helix_rod.rviz"; fi
fi
[ $demo -eq 0 ] || [ $use_running -eq 0 ] || { log "--demo starts its own scene: no --use-running-node"; exit 2; }
[ $demo -eq 0 ] || [ ${#sweep[@]} -eq 0 ] || { log "--demo plays the demo's sweep: no --sweep"; exit 2; }
if [ -n "$scene" ]; then
  [ -n "$ready" ] || { log "--scene needs --ready TEXT"; exit 2; }
  [ $demo -eq 0 ] && [ $use_running -eq 0 ] && [ ${#sweep[@]} -eq 0 ] ||
    { log "--scene starts its own scene: no --demo, --use-running-node or --sweep"; exit 2; }
fi
[ -f "$rviz_config" ] || { log "no rviz config $rviz_config"; exit 2; }
if [ -z "$size" ]; then  # the window size of the rviz config (Window Geometry), else 1024x768
  size="$(awk '/^Window Geometry:/ {g = 1} g && /^  Width:/ {w = $2} g && /^  Height:/ {h = $2}
    END {if (w && h) print w "x" h}' "$rviz_config")"
  size="${size:-1024x768}"
fi
[[ "$size" =~ ^[0-9]+x[0-9]+$ ]] || { log "--size wants WxH"; exit 2; }
for tool in Xvfb rviz import roslaunch; do
  command -v "$tool" >/dev/null || { log "missing $tool (Debian packages: xvfb rviz imagemagick; source the workspace)"; exit 1; }
done
out="$(realpath -m "$out")"
[ -z "$crop" ] || crop="$(realpath -m "$crop")"

if [ -n "$keep_logs" ]; then
  mkdir -p "$keep_logs"; logdir="$(realpath "$keep_logs")"; keep=1
else
  logdir="$(mktemp -d /tmp/rviz_screenshot.XXXXXX)"; keep=0
fi

# Processes started here, in start order; stopped in reverse order on exit. Each runs in its own session and
# process group (setsid) with SIGINT and SIGQUIT at their defaults: a script started in the background of a
# non-interactive shell has them ignored, and so would roslaunch and roscore, which stop cleanly only on SIGINT.
pids=()
names=()
ok=0
wait_gone() {  # wait_gone PID TENTHS: true once PID has exited
  local t=0
  while kill -0 "$1" 2>/dev/null && [ "$t" -lt "$2" ]; do sleep 0.1; t=$((t + 1)); done
  ! kill -0 "$1" 2>/dev/null
}
stop_all() {
  local i pid
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    pid="${pids[$i]}"
    if kill -0 "$pid" 2>/dev/null; then
      # roslaunch and roscore shut their nodes down on SIGINT; the others take SIGTERM.
      case "${names[$i]}" in
        roslaunch|roscore|load_sweep) kill -INT "$pid" 2>/dev/null || true ;;
        *) kill -TERM "$pid" 2>/dev/null || true ;;
      esac
      if ! wait_gone "$pid" 150; then
        log "${names[$i]} ($pid) did not stop: SIGTERM, then SIGKILL to its process group"
        kill -TERM -- "-$pid" 2>/dev/null || true
        wait_gone "$pid" 50 || kill -KILL -- "-$pid" 2>/dev/null || true
      fi
    fi
    wait "$pid" 2>/dev/null || true
    # Whatever is left in its process group (a child that outlived it).
    kill -TERM -- "-$pid" 2>/dev/null || true
  done
  pids=(); names=()
}
on_exit() {
  local rc=$?
  trap - EXIT INT TERM
  stop_all
  if [ $keep -eq 0 ]; then
    if [ $ok -eq 1 ]; then rm -rf "$logdir"; else log "logs kept in $logdir"; fi
  fi
  exit $rc
}
trap on_exit EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
start() {  # start NAME LOGFILE CMD...: runs CMD in the background, remembers its pid
  local name="$1" logfile="$2"; shift 2
  env --default-signal=INT,QUIT setsid "$@" >"$logfile" 2>&1 &
  pids+=($!); names+=("$name")
}
alive() {  # alive NAME: fails (with the end of its log) if the process started as NAME has exited
  local i
  for ((i = 0; i < ${#pids[@]}; i++)); do
    if [ "${names[$i]}" = "$1" ] && ! kill -0 "${pids[$i]}" 2>/dev/null; then
      log "$1 exited early; end of $logdir/$1.log:"; tail -n 20 "$logdir/$1.log" >&2 || true
      return 1
    fi
  done
  return 0
}
PY=/usr/bin/python3
master_online() { "$PY" -c 'import sys, rosgraph; sys.exit(0 if rosgraph.is_master_online() else 1)' 2>/dev/null; }
# The marker topics of the rviz config: rviz must have subscribed to each before the picture counts.
mapfile -t marker_topics < <(sed -n 's/^ *Marker Topic: *//p' "$rviz_config")
[ ${#marker_topics[@]} -gt 0 ] || marker_topics=(/helix_rod/markers)
marker_topic="${marker_topics[0]}"
subscribed() {
  "$PY" - "$1" "$2" <<'EOF' 2>/dev/null
import sys, rosgraph
topic, node = sys.argv[1], sys.argv[2]
_, subs, _ = rosgraph.Master("/rviz_screenshot").getSystemState()
sys.exit(0 if any(t == topic and any(n == node or n.startswith(node + "_") for n in ns) for t, ns in subs) else 1)
EOF
}
published() {
  "$PY" - "$1" <<'EOF' 2>/dev/null
import sys, rosgraph
pubs, _, _ = rosgraph.Master("/rviz_screenshot").getSystemState()
sys.exit(0 if any(t == sys.argv[1] and ns for t, ns in pubs) else 1)
EOF
}
elapsed() { echo $(( $(date +%s) - t_start )); }
t_start=$(date +%s)

# --- X server on a free display: Xvfb picks it (-displayfd), so two runs never race for one ----------------
w="${size%x*}"; h="${size#*x}"
env setsid Xvfb -displayfd 3 -screen 0 "${w}x${h}x24" -nolisten tcp -noreset 3>"$logdir/display" >"$logdir/Xvfb.log" 2>&1 &
pids+=($!); names+=(Xvfb)
display=""
for _ in $(seq 1 300); do
  display="$(sed -n '1{/^[0-9][0-9]*$/p}' "$logdir/display" 2>/dev/null || true)"
  [ -z "$display" ] || break
  alive Xvfb || exit 1
  sleep 0.1
done
[ -n "$display" ] || { log "Xvfb did not report a display"; exit 1; }
export DISPLAY=":$display"
log "Xvfb on $DISPLAY (${w}x${h})"

# --- ROS master: the existing one, else our own on a free port ---------------------------------------------
if master_online; then
  log "using the master at ${ROS_MASTER_URI:-http://localhost:11311}"
else
  port="$("$PY" -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])')"
  export ROS_MASTER_URI="http://localhost:$port"
  start roscore "$logdir/roscore.log" roscore -p "$port"
  until master_online; do
    alive roscore || exit 1
    [ "$(elapsed)" -lt "$timeout" ] || { log "master did not come up"; exit 1; }
    sleep 0.2
  done
  log "started a master at $ROS_MASTER_URI"
fi

# --- the node ------------------------------------------------------------------------------------------------
node_name="${marker_topic%/*}"
# node_alive NAME: the node is registered and answers (a node killed hard can stay registered).
node_alive() {
  "$PY" - "$1" <<'EOF' 2>/dev/null
import socket, sys, rosgraph
try:
    from xmlrpc.client import ServerProxy
    uri = rosgraph.Master("/rviz_screenshot").lookupNode(sys.argv[1])
    socket.setdefaulttimeout(3.0)
    code, _, _ = ServerProxy(uri).getPid("/rviz_screenshot")
    sys.exit(0 if code == 1 else 1)
except Exception:
    sys.exit(1)
EOF
}
if [ $demo -eq 1 ]; then
  for t in "${marker_topics[@]}"; do
    case "$t" in */helix_rod/markers) if node_alive "${t%/*}"; then
      log "${t%/*} is already running on this master: stop it first"; exit 1; fi ;; esac
  done
  # Parameters a former run left on the server would apply to this scene too.
  "$PY" -c 'import rosgraph; m = rosgraph.Master("/rviz_screenshot")
for n in ("/paper", "/cable", "/load_sweep", "/demo_labels", "/demo_frames"):
    m.hasParam(n) and m.deleteParam(n)' 2>/dev/null || true
  log "starting the demo's scene: demo.launch ${launch_args[*]}"
  start roslaunch "$logdir/roslaunch.log" roslaunch --wait helix_rod demo.launch rviz:=false loops:=1 rate:=20 \
    "${launch_args[@]}"
  # The sweep ends once every rod answered its last load (load_sweep.py exits 0), or fails.
  until grep -q "\[load_sweep-[0-9]*\] process has finished cleanly" "$logdir/roslaunch.log"; do
    alive roslaunch || exit 1
    if grep -q "\[load_sweep-[0-9]*\] process has died" "$logdir/roslaunch.log"; then
      log "the demo's load sweep failed; end of $logdir/roslaunch.log:"; tail -n 20 "$logdir/roslaunch.log" >&2; exit 1
    fi
    [ "$(elapsed)" -lt "$timeout" ] || { log "the demo's sweep did not end within ${timeout}s"; exit 1; }
    sleep 0.2
  done
  grep "sweep 1 done" "$logdir/roslaunch.log" | sed 's/^/[rviz_screenshot] /' >&2 || true
elif [ -n "$scene" ]; then
  if node_alive "$node_name"; then log "$node_name is already running on this master: stop it first"; exit 1; fi
  "$PY" -c 'import sys, rosgraph; m = rosgraph.Master("/rviz_screenshot"); n = sys.argv[1]
if m.hasParam(n): m.deleteParam(n)' "$node_name" 2>/dev/null || true
  log "starting the scene: $scene ${launch_args[*]}"
  start roslaunch "$logdir/roslaunch.log" roslaunch --wait helix_rod "$scene" rviz:=false "${launch_args[@]}"
  until grep -qF -- "$ready" "$logdir/roslaunch.log"; do
    alive roslaunch || exit 1
    [ "$(elapsed)" -lt "$timeout" ] || { log "the scene did not show '$ready' within ${timeout}s"; exit 1; }
    sleep 0.2
  done
  grep -F -- "$ready" "$logdir/roslaunch.log" | head -n 1 | sed 's/^/[rviz_screenshot] /' >&2 || true
elif [ $use_running -eq 0 ]; then
  if node_alive "$node_name"; then
    log "$node_name is already running on this master: stop it or pass --use-running-node"; exit 1
  fi
  # Parameters a former run left on the server would apply to this node too.
  "$PY" -c 'import sys, rosgraph; m = rosgraph.Master("/rviz_screenshot"); n = sys.argv[1]
if m.hasParam(n): m.deleteParam(n)' "$node_name" 2>/dev/null || true
  have_force=0
  for a in "${launch_args[@]+"${launch_args[@]}"}"; do case "$a" in initial_force:=*) have_force=1 ;; esac; done
  [ $have_force -eq 1 ] || launch_args+=("initial_force:=[0.0, 0.0, 4.75]" "initial_torque:=[6.0, 0.0, 0.0]")
  log "starting helix_rod_node: ${launch_args[*]}"
  start roslaunch "$logdir/roslaunch.log" roslaunch --wait helix_rod helix_rod.launch rviz:=false output:=screen \
    "${launch_args[@]}"
fi
# The node always advertises ~configuration; wait for it, and for the node to answer.
until [ $demo -eq 1 ] || [ -n "$scene" ] || { published "$node_name/configuration" && node_alive "$node_name"; }; do
  alive roslaunch || exit 1
  [ "$(elapsed)" -lt "$timeout" ] || { log "no $node_name/configuration publisher after ${timeout}s"; exit 1; }
  sleep 0.2
done

# --- a load sweep (the demo's way to reach a load along one branch) ------------------------------------------
if [ ${#sweep[@]} -eq 3 ]; then
  log "load sweep ${sweep[0]} -> ${sweep[1]} N in ${sweep[2]} steps, torque $sweep_torque"
  start load_sweep "$logdir/load_sweep.log" rosrun helix_rod load_sweep.py __name:="rviz_screenshot_sweep_$$" \
    wrench:="$node_name/wrench" configuration:="$node_name/configuration" \
    _force_start:="${sweep[0]}" _force_end:="${sweep[1]}" _steps:="${sweep[2]}" _rate:=20.0 _loops:=1 \
    _torque:="$sweep_torque" _print:=true
  i=$(( ${#pids[@]} - 1 ))
  wait "${pids[$i]}" || { log "load sweep failed:"; tail -n 20 "$logdir/load_sweep.log" >&2; exit 1; }
  grep "^F=" "$logdir/load_sweep.log" | tail -n 1 | sed 's/^/[rviz_screenshot] last load: /' >&2
fi

# --- rviz --------------------------------------------------------------------------------------------------
rviz_node="/rviz_screenshot_$$"
start rviz "$logdir/rviz.log" rviz -d "$rviz_config" __name:="${rviz_node#/}"
for t in "${marker_topics[@]}"; do
  until subscribed "$t" "$rviz_node"; do
    alive rviz || exit 1
    [ "$(elapsed)" -lt "$timeout" ] || { log "rviz did not subscribe to $t within ${timeout}s"; exit 1; }
    sleep 0.3
  done
done
log "rviz subscribed to ${marker_topics[*]} after $(elapsed)s"

# --- wait until the picture is still (the same pixels for --settle seconds), then take it -------------------
# The bottom 40 rows (rviz's status bar with its fps counter) change all the time: left out of the comparison.
frame_sum() {
  import -display "$DISPLAY" -window root -crop "${w}x$((h > 80 ? h - 40 : h))+0+0" -depth 8 rgb:- 2>/dev/null |
    md5sum | cut -d' ' -f1
}
# Milliseconds: whole seconds would let a picture count as still after little more than settle - 1 s.
now_ms() { date +%s%3N; }
settle_ms="$("$PY" -c 'import sys; print(int(round(1000 * float(sys.argv[1]))))' "$settle")"
last="$(frame_sum)"; same_since=$(now_ms); tries=0
while :; do
  sleep 0.5
  alive rviz || exit 1
  cur="$(frame_sum)"
  if [ "$cur" != "$last" ]; then last="$cur"; same_since=$(now_ms); fi
  if [ $(( $(now_ms) - same_since )) -ge "$settle_ms" ]; then break; fi
  tries=$((tries + 1))
  [ "$(elapsed)" -lt "$timeout" ] || { log "the picture did not settle within ${timeout}s; taking it anyway"; break; }
done
mkdir -p "$(dirname "$out")"
import -display "$DISPLAY" -window root "png:$out"
log "wrote $out after $(elapsed)s"
if [ -n "$crop" ]; then
  mkdir -p "$(dirname "$crop")"
  "$PY" "$SRC/scripts/rviz_image.py" crop "$out" "$crop"
  log "wrote $crop (the 3D view)"
fi
ok=1
