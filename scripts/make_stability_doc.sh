#!/usr/bin/env bash
# Regenerates docs/stability.md: builds bench/ standalone (Release) and runs stability_table, embedding the log of
# the last scripts/run_fuzz.sh run ($FUZZ_DIR/fuzz.log, default /tmp/helix_rod_fuzz) when there is one.
#   scripts/make_stability_doc.sh [--scale S]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${STABILITY_BUILD_DIR:-/tmp/helix_rod_stability_doc}"
FUZZ_LOG="${FUZZ_DIR:-/tmp/helix_rod_fuzz}/fuzz.log"
cmake -S "$ROOT/bench" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD" -j2 --target stability_table
args=(--out "$ROOT/docs/stability.md" "$@")
[ -f "$FUZZ_LOG" ] && args+=(--fuzz-log "$FUZZ_LOG")
"$BUILD/stability_table" "${args[@]}"
echo "wrote $ROOT/docs/stability.md"
