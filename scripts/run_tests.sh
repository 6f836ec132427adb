#!/usr/bin/env bash
# Every test of helix_rod: installs what is missing, builds in $HELIX_ROD_WS (default ~/.cache/helix_rod_ws),
# runs the core gtests and the rostests, and exits non-zero if any test failed or none ran.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

ensure_packages "${HELIX_ROD_PACKAGES[@]}"
ensure_hosts
build_workspace
source_workspace
cd "$HELIX_ROD_WS"
rm -rf build/test_results
# run_tests exits 0 even when tests fail: catkin_test_results decides.
catkin_make run_tests -DPYTHON_EXECUTABLE=/usr/bin/python3 -j2 || log "run_tests returned non-zero"
set +e
summary="$(catkin_test_results --all build/test_results)"
rc=$?
set -e
echo "$summary"
total="$(echo "$summary" | sed -n 's/^Summary: \([0-9]*\) tests.*/\1/p')"
if [ -z "$total" ] || [ "$total" -eq 0 ]; then
  log "no test results found"
  exit 1
fi
errors="$(echo "$summary" | sed -n 's/^Summary: [0-9]* tests, \([0-9]*\) errors, \([0-9]*\) failures.*/\1 \2/p')"
read -r e f <<<"$errors"
echo "$((total - e - f)) passed, $((e + f)) failed"
exit $rc
