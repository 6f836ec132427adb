#!/usr/bin/env bash
# The main job: installs what is missing, builds in $HELIX_ROD_WS (default ~/.cache/helix_rod_ws) and runs the
# demo (launch/demo.launch: the paper's rod under a rising force). With a display it opens rviz and loops;
# without one it runs headless, plays one sweep, prints each solved configuration and exits.
# Extra arguments go to roslaunch, e.g.  bash scripts/run_demo.sh loops:=3 rviz:=false
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

pkgs=("${HELIX_ROD_PACKAGES[@]}")
if [ -n "${DISPLAY:-}" ]; then pkgs+=(rviz); fi
ensure_packages "${pkgs[@]}"
ensure_hosts
build_workspace
source_workspace
if [ -n "${DISPLAY:-}" ]; then
  exec roslaunch helix_rod demo.launch "$@"
else
  log "no DISPLAY: headless demo (rviz:=false, one sweep)"
  exec roslaunch helix_rod demo.launch rviz:=false loops:=1 "$@"
fi
