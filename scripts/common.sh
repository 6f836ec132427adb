#!/usr/bin/env bash
# Shared set-up for scripts/run_demo.sh and scripts/run_tests.sh: Debian packages and a catkin workspace
# outside the source tree. Source it; it defines ensure_packages and build_workspace.
set -euo pipefail

HELIX_ROD_SRC="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
HELIX_ROD_WS="${HELIX_ROD_WS:-$HOME/.cache/helix_rod_ws}"
# System tools first: a pyenv python3 earlier on PATH lacks catkin_pkg and rospy.
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"

# Build and test dependencies (Debian 12's own ROS 1 packages; see README).
HELIX_ROD_PACKAGES=(build-essential cmake catkin ros-core-dev libtf2-ros-dev libtf2-eigen-dev
  libtf2-geometry-msgs-dev libeigen3-dev libgsl-dev libgtest-dev python3-rostest python3-nav-msgs
  python3-geometry-msgs python3-visualization-msgs libvisualization-msgs-dev libnav-msgs-dev
  libdiagnostic-msgs-dev python3-diagnostic-msgs rosbash rviz xvfb imagemagick python3-pil
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure libnodeletlib-dev libnodeletlib-tools
  libnodelet-dev valgrind python3-tf2-ros libompl-dev)

log() { echo "[helix_rod] $*" >&2; }

# ensure_packages PKG...: installs the Debian packages that are missing (apt-get, as root or with sudo).
ensure_packages() {
  local missing=()
  local p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  log "installing missing Debian packages: ${missing[*]}"
  local SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { log "need root or sudo to install: ${missing[*]}"; return 1; }
    SUDO="sudo"
  fi
  export DEBIAN_FRONTEND=noninteractive
  if ! $SUDO apt-get install -y --no-install-recommends "${missing[@]}"; then
    $SUDO apt-get update
    $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
  fi
}

# roslaunch and rostest need localhost (and this host's name) to resolve.
ensure_hosts() {
  if ! getent hosts localhost >/dev/null; then
    if [ -w /etc/hosts ]; then echo "127.0.0.1 localhost" >> /etc/hosts; else log "localhost does not resolve"; fi
  fi
  local h
  h="$(hostname)"
  if ! getent hosts "$h" >/dev/null; then
    if [ -w /etc/hosts ]; then echo "127.0.0.1 $h" >> /etc/hosts; else export ROS_HOSTNAME=localhost; fi
  fi
}

# build_workspace [extra catkin_make args]: builds the package in $HELIX_ROD_WS (created if needed).
build_workspace() {
  mkdir -p "$HELIX_ROD_WS/src"
  ln -sfn "$HELIX_ROD_SRC" "$HELIX_ROD_WS/src/helix_rod"
  # Python tests see generated messages only if this exists before the first configure.
  mkdir -p "$HELIX_ROD_WS/devel/lib/python3/dist-packages"
  local flags=(-DCMAKE_BUILD_TYPE=Release)
  # HELIX_ROD_CORE_GTEST=OFF: without test_core (see CMakeLists.txt); default ON.
  local core_gtest="-DHELIX_ROD_CORE_GTEST=${HELIX_ROD_CORE_GTEST:-ON}"
  # HELIX_ROD_BENCHMARKS=OFF: without bench/ (see CMakeLists.txt); default ON.
  local benchmarks="-DHELIX_ROD_BENCHMARKS=${HELIX_ROD_BENCHMARKS:-ON}"
  if [ -n "${HELIX_ROD_SANITIZE:-}" ]; then
    # e.g. HELIX_ROD_SANITIZE=address,undefined: the core, the node and every test binary instrumented.
    local f="-fsanitize=${HELIX_ROD_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all"
    flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS=$f" "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=${HELIX_ROD_SANITIZE}"
      "-DCMAKE_SHARED_LINKER_FLAGS=-fsanitize=${HELIX_ROD_SANITIZE}")
    # The nodelet manager (/usr/lib/nodelet/nodelet) is not instrumented but loads our instrumented plugin:
    # the ASan runtime must come first, so test_nodelet.test starts it with this prefix.
    if [[ "$HELIX_ROD_SANITIZE" == *address* ]]; then
      export HELIX_ROD_MANAGER_PREFIX="env LD_PRELOAD=$(gcc -print-file-name=libasan.so)"
    fi
    # ROS keeps singletons alive until exit: leak reports there are not ours. Any other finding aborts.
    export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}"
    export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
  fi
  log "building in $HELIX_ROD_WS ${HELIX_ROD_SANITIZE:+(sanitizers: $HELIX_ROD_SANITIZE)}"
  (cd "$HELIX_ROD_WS" && catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 "${flags[@]}" "$core_gtest" "$benchmarks" "$@")
}

source_workspace() {
  set +u
  # shellcheck disable=SC1091
  source "$HELIX_ROD_WS/devel/setup.bash"
  set -u
}

# The demo scripts' set-up: with --no-build as $1 the workspace as it is (sourced, or $HELIX_ROD_WS), else install
# what is missing (rviz too with a display), build and source. Sets DEMO_LAUNCHER (scripts/roslaunch_until.py).
prepare_demo() {
  if [ "${1:-}" = "--no-build" ]; then
    rospack find helix_rod >/dev/null 2>&1 || source_workspace
  else
    local pkgs=("${HELIX_ROD_PACKAGES[@]}")
    if [ -n "${DISPLAY:-}" ]; then pkgs+=(rviz); fi
    ensure_packages "${pkgs[@]}"
    ensure_hosts
    build_workspace
    source_workspace
  fi
  DEMO_LAUNCHER="$(rospack find helix_rod)/scripts/roslaunch_until.py"
}
