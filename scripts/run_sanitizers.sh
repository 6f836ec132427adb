#!/usr/bin/env bash
# Builds the ROS-free core and its gtests (test/core/standalone) with AddressSanitizer and
# UndefinedBehaviorSanitizer, every finding fatal, in a temporary directory, and runs test_core.
#   scripts/run_sanitizers.sh            (SANITIZER_BUILD_DIR=... to keep the build, JOBS=... for make -j)
# Exits non-zero on a build failure, a failed test or any sanitizer report.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${SANITIZER_BUILD_DIR:-$(mktemp -d /tmp/helix_rod_sanitizers.XXXXXX)}"
JOBS="${JOBS:-2}"
FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1"
echo "[sanitizers] building in $BUILD"
cmake -S "$ROOT/test/core/standalone" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS="$FLAGS" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build "$BUILD" -j"$JOBS"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
echo "[sanitizers] running test_core under ASan + UBSan"
"$BUILD/test_core" "$@"
echo "[sanitizers] test_core passed under AddressSanitizer and UndefinedBehaviorSanitizer"
