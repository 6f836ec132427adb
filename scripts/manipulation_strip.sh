#!/usr/bin/env bash
# The README's pictures of the manipulation demo: rviz screenshots (scripts/rviz_screenshot.sh --scene, under Xvfb)
# of launch/manipulation_demo.launch stopped at its stages (stop_after:=preview, plan, following, goal: the script
# holds the gripper there), stacked into one picture strip.
#
# Usage: scripts/manipulation_strip.sh [--out DIR] [--stages "preview plan following goal"] [--keep DIR] [arg:=value ...]
#   --out DIR      where manipulation_strip.png goes (default docs/images of the source tree)
#   --stages "…"   the stages of the frames (default "preview plan following goal")
#   --keep DIR     keep the frames and rviz_screenshot.sh's logs in DIR (default: a temporary folder)
#   The arguments go to manipulation_demo.launch (e.g. goal:=[0.7, 0.2, 0.1]).
# Each frame is one run of the demo up to that stage (about 20 s). Needs: a built workspace sourced, xvfb, rviz,
# imagemagick, python3-pil. Exit status 0 on success.
set -euo pipefail
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$SRC/docs/images"
stages="preview plan following goal"
keep=""
args=()
log() { echo "[manipulation_strip] $*" >&2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift ;;
    --stages) stages="$2"; shift ;;
    --keep) keep="$2"; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//' >&2; exit 2 ;;
    *:=*) args+=("$1") ;;
    *) log "unknown argument $1"; exit 2 ;;
  esac
  shift
done
command -v convert >/dev/null || { log "missing convert (Debian: imagemagick)"; exit 1; }
if [ -n "$keep" ]; then mkdir -p "$keep"; work="$(realpath "$keep")"; else work="$(mktemp -d /tmp/manipulation_strip.XXXXXX)"; fi
[ -n "$keep" ] || trap 'rm -rf "$work"' EXIT
mkdir -p "$out"

frames=()
for s in $stages; do
  case "$s" in preview|plan|following|goal) ;; *) log "unknown stage $s"; exit 2 ;; esac
  log "frame: stage $s"
  bash "$SRC/scripts/rviz_screenshot.sh" --scene manipulation_demo.launch --ready "[stage] holding here" \
    --rviz-config "$SRC/rviz/manipulation.rviz" --keep-logs "$work/logs_$s" --crop "$work/frame_$s.png" \
    "$work/full_$s.png" "stop_after:=$s" "hold:=0" "${args[@]+"${args[@]}"}"
  grep -F "[stage] $s" "$work/logs_$s/roslaunch.log" | head -n 1 | sed 's/^/[manipulation_strip] /' >&2 || true
  frames+=("$work/frame_$s.png")
done
[ ${#frames[@]} -gt 0 ] || { log "no frame"; exit 2; }
convert "${frames[@]}" -background "rgb(239,239,239)" -splice 0x6 -append -chop 0x6 +dither -colors 64 \
  "PNG8:$out/manipulation_strip.png"
log "wrote $out/manipulation_strip.png (${#frames[@]} frames)"
