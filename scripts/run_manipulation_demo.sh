#!/usr/bin/env bash
# The manipulation demo (launch/manipulation_demo.launch): a steel rod held between a fixed base and a gripper moved
# in tf; the rod is carried to the start, the gripper's turn in place to the goal is previewed (it snaps, 0.19 J),
# a plan that never snaps is found and followed. Installs what is missing and builds in $HELIX_ROD_WS (default ~/.cache/helix_rod_ws) like
# scripts/run_demo.sh, then: with a display, rviz (rviz/manipulation.rviz) and the gripper going back and forth until
# Ctrl-C or until rviz is closed; without one, headless: one run to the goal, each stage printed, then the exit.
# Extra arguments go to roslaunch, e.g.  bash scripts/run_manipulation_demo.sh print:=true rviz:=false
#   --no-build (first argument): use the workspace as it is (already built; sourced, or $HELIX_ROD_WS).
# Exit status: the demo's (scripts/roslaunch_until.py): 0 when every stage did what it says, or after Ctrl-C;
# non-zero when one did not (the approach snapped, the preview failed or did not snap, no plan, the plan unsafe, the rod not following), the node failed,
# or the build did.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

prepare_demo "${1:-}"
[ "${1:-}" != "--no-build" ] || shift
launcher="$DEMO_LAUNCHER"
headless=0
[ -n "${DISPLAY:-}" ] || headless=1
for a in "$@"; do [ "$a" != "rviz:=false" ] || headless=1; done
if [ $headless -eq 0 ]; then
  exec /usr/bin/python3 "$launcher" --until manipulation_demo --until rviz helix_rod manipulation_demo.launch "$@"
else
  log "headless manipulation demo (rviz:=false, one run to the goal)"
  exec /usr/bin/python3 "$launcher" --until manipulation_demo helix_rod manipulation_demo.launch rviz:=false \
    loops:=1 hold:=0 "$@"
fi
