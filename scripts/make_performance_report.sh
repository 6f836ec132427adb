#!/usr/bin/env bash
# Regenerates docs/performance.md, docs/images/perf_*.png and docs/data/perf_*.csv (issue "Error against run time"):
# builds bench/ standalone (Release, no ROS needed) and runs error_vs_runtime and bench_core, then assembles the
# markdown with the machine it ran on (nproc, CPU model, load average at start and end).
#
#   scripts/make_performance_report.sh [--quick] [--budget SECONDS] [--baseline REV | --no-baseline]
#
#   --quick            few settings, short timing (a smoke test of the pipeline; the figures are not for the record)
#   --budget SECONDS   timing budget per setting of error_vs_runtime (default here 0.3; the program's own 0.15)
#   --baseline REV     git revision whose bench_core is built and measured in the same run as the "before" of the
#                      1 us solve section (default 178c656: the solver before issue 12 item 5, with bench_core's
#                      --profile_iterations); skipped when the revision is not in the repository
#   --baseline17 REV   git revision whose bench_core is the "before" of the chart's derivative section (default 476316f:
#                      the clamped chart, solves and verdicts before issue 17, with their benchmarks)
# Environment: PERF_BUILD_DIR (default /tmp/helix_rod_perf_build), PERF_OUT_DIR (default: docs/ of this tree).
#
# Needs cmake, a C++17 compiler, libeigen3-dev, libgsl-dev, gnuplot-nox (the PNGs), libbenchmark-dev (bench_core;
# without it the micro-benchmark sections are left out) and valgrind (instruction counts by callgrind; without it
# that section is left out). A full run takes 5-10 minutes on 2 cores.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${PERF_BUILD_DIR:-/tmp/helix_rod_perf_build}"
DOCS="${PERF_OUT_DIR:-$ROOT/docs}"
QUICK=()
BUDGET=(--budget 0.3)
BASE_REV=178c656
# The "before" of the chart's derivative (issue 17): main's core with bench_core's clamped benchmarks (476316f).
BASE17_REV=476316f
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) QUICK=(--quick); BUDGET=(); shift ;;
    --budget) BUDGET=(--budget "$2"); shift 2 ;;
    --baseline) BASE_REV="$2"; shift 2 ;;
    --no-baseline) BASE_REV=""; BASE17_REV=""; shift ;;
    --baseline17) BASE17_REV="$2"; shift 2 ;;
    -h|--help) sed -n 2,19p "$0"; exit 0 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done

log() { echo "[make_performance_report] $*" >&2; }

log "building bench/ in $BUILD (Release)"
cmake -S "$ROOT/bench" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD" -j2 --target error_vs_runtime >/dev/null
HAVE_BENCH_CORE=1
cmake --build "$BUILD" -j2 --target bench_core >/dev/null 2>&1 || HAVE_BENCH_CORE=0

TMP="$(mktemp -d /tmp/helix_rod_perf.XXXXXX)"
trap 'rm -rf "$TMP"' EXIT

BUDGET_S="${BUDGET[1]:-$([ ${#QUICK[@]} -gt 0 ] && echo 0.003 || echo 0.15)}"
CPU="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
NPROC="$(nproc)"
LOAD_START="$(cut -d' ' -f1-3 /proc/loadavg)"
DATE="$(date -u '+%Y-%m-%d %H:%M UTC')"
REV="$(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown)"
if [ -n "$(git -C "$ROOT" status --porcelain -- src include bench 2>/dev/null)" ]; then REV="$REV + uncommitted changes"; fi
CXX_ID="$(grep -m1 '^CMAKE_CXX_COMPILER:' "$BUILD/CMakeCache.txt" | cut -d= -f2)"
CXX_VER="$("$CXX_ID" --version 2>/dev/null | head -1 || echo unknown)"

log "running error_vs_runtime ${QUICK[*]:-} ${BUDGET[*]:-}"
T0=$(date +%s)
"$BUILD/error_vs_runtime" --out "$TMP" "${QUICK[@]}" "${BUDGET[@]}" > "$TMP/error_vs_runtime.log"
T1=$(date +%s)
if [ "$HAVE_BENCH_CORE" = 1 ]; then
  log "running bench_core"
  if [ ${#QUICK[@]} -gt 0 ]; then BC=(--benchmark_repetitions=3 --benchmark_min_time=0.01); else BC=(--benchmark_repetitions=7 --benchmark_min_time=0.1); fi
  "$BUILD/bench_core" "${BC[@]}" --benchmark_report_aggregates_only=true --benchmark_color=false \
    > "$TMP/bench_core.txt" 2> "$TMP/bench_core.err"
fi
# The "before" of the 1 us solve: the baseline revision's bench_core, built from its own source, timed right after.
HAVE_BASE=0
if [ "$HAVE_BENCH_CORE" = 1 ] && [ -n "$BASE_REV" ] && git -C "$ROOT" cat-file -e "$BASE_REV^{commit}" 2>/dev/null; then
  log "building the baseline $BASE_REV's bench_core"
  BASE_DIR="$BUILD/baseline_$BASE_REV"
  rm -rf "$BASE_DIR/src"
  mkdir -p "$BASE_DIR/src"
  git -C "$ROOT" archive "$BASE_REV" | tar -x -C "$BASE_DIR/src"
  if cmake -S "$BASE_DIR/src/bench" -B "$BASE_DIR/build" -DCMAKE_BUILD_TYPE=Release >/dev/null &&
     cmake --build "$BASE_DIR/build" -j2 --target bench_core >/dev/null 2>&1; then
    HAVE_BASE=1
    BASE_BIN="$BASE_DIR/build/bench_core"
    log "timing the baseline (solveWrench)"
    "$BASE_BIN" "${BC[@]}" --benchmark_filter='64_sin|^solveWrench/' --benchmark_report_aggregates_only=true \
      --benchmark_color=false > "$TMP/bench_base.txt" 2> /dev/null
    # And the current solve again, right after, for a before/after pair a few seconds apart.
    "$BUILD/bench_core" "${BC[@]}" --benchmark_filter='64_sin|^solveWrench' --benchmark_report_aggregates_only=true \
      --benchmark_color=false > "$TMP/bench_after.txt" 2> /dev/null
  fi
fi
# The "before" of issue 17: the clamped rows of the baseline17 revision's bench_core, timed right after this run's.
HAVE_BASE17=0
CLAMPED_FILTER='64_sin|^clamped(Rod|Pose|SolveWrench|SolvePose|Stability)/'
if [ "$HAVE_BENCH_CORE" = 1 ] && [ -n "$BASE17_REV" ] && git -C "$ROOT" cat-file -e "$BASE17_REV^{commit}" 2>/dev/null; then
  log "building the issue-17 baseline $BASE17_REV's bench_core"
  BASE17_DIR="$BUILD/baseline_$BASE17_REV"
  rm -rf "$BASE17_DIR/src"
  mkdir -p "$BASE17_DIR/src"
  git -C "$ROOT" archive "$BASE17_REV" | tar -x -C "$BASE17_DIR/src"
  if cmake -S "$BASE17_DIR/src/bench" -B "$BASE17_DIR/build" -DCMAKE_BUILD_TYPE=Release >/dev/null &&
     cmake --build "$BASE17_DIR/build" -j2 --target bench_core >/dev/null 2>&1; then
    HAVE_BASE17=1
    BASE17_BIN="$BASE17_DIR/build/bench_core"
    log "timing the clamped benchmarks, before ($BASE17_REV) and after, back to back"
    "$BASE17_BIN" "${BC[@]}" --benchmark_filter="$CLAMPED_FILTER" --benchmark_report_aggregates_only=true \
      --benchmark_color=false > "$TMP/bench17_base.txt" 2> /dev/null
    "$BUILD/bench_core" "${BC[@]}" --benchmark_filter="$CLAMPED_FILTER" --benchmark_report_aggregates_only=true \
      --benchmark_color=false > "$TMP/bench17_after.txt" 2> /dev/null
  fi
fi
# Instructions per call: callgrind counts only the timed loops (bench_core --profile_iterations), at N and 2N
# iterations; the difference / N is one call, without the program's fixed cost. Repeatable on a shared machine.
HAVE_CG=0
CG_LOADS="paper many_turns microwire compressed table1"
instr() {  # instr BINARY BENCHMARK -> instructions per call
  local n1=200 n2=400 a b
  a=$(valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file=/dev/null "$1" \
      --benchmark_filter="^$2/iterations:" --profile_iterations=$n1 2>&1 | sed -n 's/.*Collected : //p')
  b=$(valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file=/dev/null "$1" \
      --benchmark_filter="^$2/iterations:" --profile_iterations=$n2 2>&1 | sed -n 's/.*Collected : //p')
  if [ -n "$a" ] && [ -n "$b" ]; then echo $(( (b - a) / (n2 - n1) )); else echo "-"; fi
}
if [ "$HAVE_BENCH_CORE" = 1 ] && command -v valgrind >/dev/null && command -v callgrind_annotate >/dev/null; then
  HAVE_CG=1
  log "counting instructions (valgrind --tool=callgrind)"
  : > "$TMP/instr.txt"
  for bm in reference/64_sin $(for l in $CG_LOADS; do echo solveWrench/$l; done) \
            $(for l in $CG_LOADS; do echo solveWrenchSelected/$l solveWrenchSelected/$l/previous; done); do
    after=$(instr "$BUILD/bench_core" "$bm")
    before="-"
    case "$bm" in reference/*|solveWrench/*) [ "$HAVE_BASE" = 1 ] && before=$(instr "$BASE_BIN" "$bm") ;; esac
    echo "$bm $before $after" >> "$TMP/instr.txt"
  done
  # Issue 17: the clamped chart, its derivative, the solves and the verdicts, before and after.
  : > "$TMP/instr17.txt"
  for bm in clampedRod/generic clampedPose/generic clampedJacobian/generic clampedJacobian.at/generic \
            clampedTipMomentJacobian/generic clampedSolveWrench/warm clampedSolvePose/warm \
            clampedStability/both_ends/generic clampedStability/cantilever/generic \
            clampedStability/both_ends/compressed clampedStability/cantilever/compressed; do
    after=$(instr "$BUILD/bench_core" "$bm")
    before="-"
    [ "$HAVE_BASE17" = 1 ] && before=$(instr "$BASE17_BIN" "$bm")
    echo "$bm $before $after" >> "$TMP/instr17.txt"
  done
  # Where they go: inclusive counts per function (after inlining) for the two paths on the paper load.
  for bm in solveWrench/paper solveWrenchSelected/paper; do
    f="$TMP/cg_$(echo "$bm" | tr / _).out"
    valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$f" "$BUILD/bench_core" \
      --benchmark_filter="^$bm/iterations:" --profile_iterations=1000 >/dev/null 2>&1
    callgrind_annotate --inclusive=yes "$f" 2>/dev/null | grep -E 'helix_rod::|libm\.so|libc\.so' \
      | grep -Ev 'benchmark::|BM\(|libc-start|below main' \
      | sed -E 's/ \[[^]]*\]$//; s/^ *([0-9,]+) \([^)]*\) +[^:]*:/\1 /; s/\(helix_rod::[^()]*(\([^()]*\))?[^()]*\)/(...)/g' \
      | awk '{v = $1; gsub(",", "", v); $1 = ""; printf "%7.2fk %s\n", v / 1e6, substr($0, 2)}' \
      | cut -c1-110 | head -14 > "$f.top"
  done
fi
T2=$(date +%s)
LOAD_END="$(cut -d' ' -f1-3 /proc/loadavg)"

mkdir -p "$DOCS/images" "$DOCS/data"
for f in error_vs_runtime cost_growth; do
  [ -f "$TMP/$f.png" ] && cp "$TMP/$f.png" "$DOCS/images/perf_$f.png"
  cp "$TMP/$f.csv" "$DOCS/data/perf_$f.csv"
done

# --- The 1 us solve (issue 12 item 5) -------------------------------------------------------------------------
# Median aggregates of a bench_core console output (any version): name, wall time [ns], CPU time [ns], CPU time /
# the CPU time of reference/64_sin of the same output.
median_rows() {
  awk '
    function ns(v, u) { return u == "us" ? v * 1e3 : (u == "ms" ? v * 1e6 : (u == "s" ? v * 1e9 : v)) }
    /_median / { n = $1; sub(/_median$/, "", n); r[n] = ns($2, $3); c[n] = ns($4, $5); order[++k] = n }
    END { s = c["reference/64_sin"]; for (i = 1; i <= k; ++i) { n = order[i]; printf "%s %.0f %.0f %.4f\n", n, r[n], c[n], (s > 0 ? c[n] / s : 0) } }' "$1"
}
fmt_ns() { awk -v t="$1" 'BEGIN { if (t >= 1000) printf "%.2f us", t / 1000; else printf "%.0f ns", t }'; }
chart17_section() {
  echo
  echo "## The chart's derivative (issue 17)"
  echo
  echo "The clamped chart, its derivative (\`ClampedJacobian\`, docs/clamped.md §1b), the clamped solves warm and cold"
  echo "(w_3d, p_3d of docs/clamped.md) and the verdicts of clamped charts (docs/stability_of_equilibria.md), before"
  echo "(revision \`$BASE17_REV\`: the same benchmarks on the core before issue 17) and after, timed back to back in this"
  echo "run (median CPU time; wall time in the full output below) and counted by callgrind (instructions per call, the"
  echo "figure the other jobs of this machine do not move)."
  echo
  if [ "$HAVE_BASE17" = 1 ]; then
    echo "| benchmark | before: CPU time | after: CPU time | after / before |"
    echo "|---|---|---|---|"
    median_rows "$TMP/bench17_base.txt" | awk '$1 ~ /^clamped/ {print $1, $3}' | sort > "$TMP/b17.txt"
    median_rows "$TMP/bench17_after.txt" | awk '$1 ~ /^clamped/ {print $1, $3}' | sort > "$TMP/a17.txt"
    join -a 2 -e - -o 0,1.2,2.2 "$TMP/b17.txt" "$TMP/a17.txt" | awk '{printf "| %s | %s | %s ns | %s |\n", $1, ($2 == "-" ? "-" : $2 " ns"), $3, ($2 == "-" ? "-" : sprintf("%.2f", $3 / $2))}'
    echo
  fi
  if [ "$HAVE_CG" = 1 ] && [ -s "$TMP/instr17.txt" ]; then
    echo "| benchmark (callgrind) | before: instructions | after: instructions | after / before |"
    echo "|---|---|---|---|"
    awk '{printf "| %s | %s | %s | %s |\n", $1, $2, $3, ($2 == "-" || $2 == 0 ? "-" : sprintf("%.2f", $3 / $2))}' "$TMP/instr17.txt"
    echo
  fi
}
onems_section() {
  median_rows "$TMP/bench_core.txt" > "$TMP/rows.txt"
  echo
  echo "## The 1 us solve (issue 12 item 5)"
  echo
  echo "Targets: every branch of a wrench (\`solveWrench\`) in <= 1 us median on every benchmark load, and the branch"
  echo "the node publishes alone (\`solveWrenchSelected\`: the default rule, or the branch nearest to a previous one,"
  echo "here the branch of a load 1 % away) in <= 0.5 us. Judged on the median CPU time of bench_core above (the wall"
  echo "time also counts the time other jobs on this shared machine hold the core; both are shown)."
  echo
  echo "| target | load | median CPU time | median wall time | CPU time / 64 sin calls | |"
  echo "|---|---|---|---|---|---|"
  awk '$1 ~ /^solveWrench\// {n = $1; sub("solveWrench/", "", n); printf "| all branches <= 1 us | %s | %s ns | %s ns | %.3g | %s |\n", n, $3, $2, $4, ($3 <= 1000 ? "met" : "NOT met")}' "$TMP/rows.txt"
  awk '$1 ~ /^solveWrenchSelected\// {n = $1; sub("solveWrenchSelected/", "", n); printf "| selected branch <= 0.5 us | %s | %s ns | %s ns | %.3g | %s |\n", n, $3, $2, $4, ($3 <= 500 ? "met" : "NOT met")}' "$TMP/rows.txt"
  local worst_all worst_sel
  worst_all=$(awk '$1 ~ /^solveWrench\// && $3 > m {m = $3} END {print m + 0}' "$TMP/rows.txt")
  worst_sel=$(awk '$1 ~ /^solveWrenchSelected\// && $3 > m {m = $3} END {print m + 0}' "$TMP/rows.txt")
  echo
  local rat_all rat_sel
  rat_all=$(awk '$1 ~ /^solveWrench\// && $4 > m {m = $4} END {print m + 0}' "$TMP/rows.txt")
  rat_sel=$(awk '$1 ~ /^solveWrenchSelected\// && $4 > m {m = $4} END {print m + 0}' "$TMP/rows.txt")
  local clk
  clk=$(awk '$1 == "reference/steady_clock_now" {print $3}' "$TMP/rows.txt")
  [ -n "$clk" ] && echo "Every solve reads the clock twice for its \`solve_time\` (issue 12 item 4); one read costs $clk ns here (bench_core's \`reference/steady_clock_now\`), so $((2 * clk)) ns of each time above."
  echo
  echo "Worst load: all branches $(fmt_ns "$worst_all") CPU ($(awk -v t="$worst_all" 'BEGIN {print (t <= 1000 ? "target met" : "target NOT met, " sprintf("%.2f", t / 1000) "x the 1 us")}')), selected branch $(fmt_ns "$worst_sel") CPU ($(awk -v t="$worst_sel" 'BEGIN {print (t <= 500 ? "target met" : "target NOT met, " sprintf("%.2f", t / 500) "x the 0.5 us")}')). The"
  echo "load average during this run is in the Machine table; at the 64 sin calls' time of a quiet run of this machine"
  echo "(566.6 ns, the report of 2026-12-13) the worst ratios, $rat_all and $rat_sel, would be about"
  echo "$(awk -v r="$rat_all" 'BEGIN {printf "%.2f", r * 0.5666}') us and $(awk -v r="$rat_sel" 'BEGIN {printf "%.2f", r * 0.5666}') us (an estimate across runs, not a measurement)."
  if [ "$HAVE_BASE" = 1 ]; then
    echo
    echo "Before and after, timed a few seconds apart in this run (the baseline is revision \`$BASE_REV\`, the solver"
    echo "before this work, built from its own source; CPU time over the 64 sin calls of the same program run):"
    echo
    echo "| load | before: CPU time | / 64 sin | after: CPU time | / 64 sin | after / before |"
    echo "|---|---|---|---|---|---|"
    median_rows "$TMP/bench_base.txt" | awk '$1 ~ /^solveWrench\// {print $1, $3, $4}' | sort > "$TMP/b.txt"
    median_rows "$TMP/bench_after.txt" | awk '$1 ~ /^solveWrench\// {print $1, $3, $4}' | sort > "$TMP/a.txt"
    join "$TMP/b.txt" "$TMP/a.txt" | awk '{split($1, n, "/"); printf "| %s | %s ns | %.3g | %s ns | %.3g | %.2f |\n", n[2], $2, $3, $4, $5, $5 / $3}'
  fi
  if [ "$HAVE_CG" = 1 ]; then
    echo
    echo "### Instructions per call (valgrind --tool=callgrind)"
    echo
    echo "Counted in bench_core's timed loops only (\`bench_core --profile_iterations=N\` under"
    echo "\`valgrind --tool=callgrind --collect-atstart=no\`, at N = 200 and 400: the difference / 200 is one call)."
    echo "Instruction counts do not depend on the other jobs of this machine; time follows them only roughly (the"
    echo "solve is a chain of dependent divisions and square roots, and the clock reads are not counted: vDSO)."
    echo
    echo "| benchmark | before ($BASE_REV) | after | after / before | after / 64 sin calls |"
    echo "|---|---|---|---|---|"
    local sin_after
    sin_after=$(awk '$1 == "reference/64_sin" {print $3}' "$TMP/instr.txt")
    awk -v s="$sin_after" '{r = ($2 == "-" || $3 == "-") ? "-" : sprintf("%.2f", $3 / $2); q = ($3 == "-" || s == "-") ? "-" : sprintf("%.2f", $3 / s); printf "| %s | %s | %s | %s | %s |\n", $1, $2, $3, r, q}' "$TMP/instr.txt"
    local f1="$TMP/cg_solveWrench_paper.out.top" f2="$TMP/cg_solveWrenchSelected_paper.out.top"
    echo
    echo "Where the instructions of one call go (inclusive, thousands of instructions per call, after inlining):"
    echo
    echo '```'
    echo "solveWrench/paper"
    cat "$f1"
    echo
    echo "solveWrenchSelected/paper"
    cat "$f2"
    echo '```'
    local tot roots frame
    tot=$(awk '/solveWrenchSelected/ {sub("k", "", $1); print $1; exit}' "$f2")
    roots=$(awk '/helixRoots/ {sub("k", "", $1); print $1; exit}' "$f2")
    frame=$(awk '/wrenchFrame/ {sub("k", "", $1); print $1; exit}' "$f2")
    if [ -n "$tot" ] && [ -n "$roots" ] && [ -n "$frame" ]; then
      echo
      echo "The selected branch alone still needs every root of the load: the branch rule compares every branch (the"
      echo "tension branch of lowest energy, or the branch nearest to the previous one), and the answer must be the"
      echo "one solveWrench + selectBranch give, with the same checks (a branch dropped by the residual safety net, a"
      echo "load that overflows). \`helixRoots\` (the root isolation, the Halley searches in the half-angle variable and"
      echo "the polish of every root) is $(awk -v a="$roots" -v b="$tot" 'BEGIN {printf "%.0f", 100 * a / b}') % of the selected path's instructions and \`wrenchFrame\` (the load's"
      echo "axis frame and quartic, with the fma-exact F x M and F . M) $(awk -v a="$frame" -v b="$tot" 'BEGIN {printf "%.0f", 100 * a / b}') %; building the poses of one branch instead"
      echo "of all saves the rest, which is why the selected path costs"
      echo "$(awk -v a="$worst_sel" -v b="$worst_all" 'BEGIN {if (b > 0) printf "%.0f", 100 * a / b; else printf "?"}') % of the all-branches solve (worst loads, CPU time) and not the half the target asks."
    fi
  fi
}

MD="$DOCS/performance.md"
{
  cat <<EOF
# Performance: error against run time

<!-- Generated by scripts/make_performance_report.sh${QUICK[*]:+ ${QUICK[*]}}; do not edit by hand. -->

Every method of the issue "Error against run time" on the same loads: the package's closed-form helix solve
(\`solveWrench\`, all branches; with the centerline and the tube), the paper's steepest descent on the four
constants (\`steepest_descent.h\`), GSL integration of the Cosserat equations from the tip state (adaptive rk8pd
and rkf45, fixed-step RK4) and the discretised rod (\`discrete_rod.h\`, Newton).

Regenerate everything on this page (tables, \`images/perf_*.png\`, \`data/perf_*.csv\`) with

    scripts/make_performance_report.sh

(builds \`bench/\` standalone in \`\$PERF_BUILD_DIR\`, default /tmp/helix_rod_perf_build; in a catkin workspace the
same programs are \`rosrun helix_rod error_vs_runtime --out DIR\` and \`rosrun helix_rod bench_core\`).

## Machine

| | |
|---|---|
| date | $DATE |
| source | $REV |
| CPU | $CPU |
| nproc | $NPROC |
| compiler | $CXX_VER, Release (-O3) |
| load average (1, 5, 15 min) at start | $LOAD_START |
| load average at end | $LOAD_END |
| run time | error_vs_runtime $((T1 - T0)) s, bench_core $((T2 - T1)) s |

The machine is shared (other jobs, among them a fuzzer, run on its cores while this is measured), so absolute
times are noisy and can be inflated; **the claims rest on ratios** of times measured in the same run, a few
seconds apart: time / closed-form solve time of the same load.

## How it is measured

- **Error**: the largest deviation of the method's centerline points from the reference, divided by L. The
  reference is the closed-form helix recomputed in long double from the same double inputs (frame, R, M_par, and
  the branch angle by Newton on h(beta) in long double; \`bench/bench_common.h\`). Errors below 1e-17 are shown
  as 1e-17 (not resolved). Points: closed form 1001 (solve) or N (centerline); steepest descent and the ODE 11
  uniform points; the discretised rod its N + 1 nodes.
- **Residual**: closed form and steepest descent: their own equation residuals (relative); ODE: drift of the two
  first integrals (M3 and the Hamiltonian) and the frame's orthonormality defect; discretised rod: the scaled
  force/moment balance of its Newton solve.
- **Time**: median of repeated runs (batches of >= 20 us, a budget of about ${BUDGET_S} s per setting), one warm-up call first.
  The ratio column is time / closed-form solve time of the same load.
- **Starts**: the ODE integrates from the exact tip state of the closed form (an initial-value problem, the
  cheapest possible use of an integrator: a real boundary-value solve by shooting needs several such
  integrations); the discretised rod starts from the sampled closed form perturbed by 0.01 rad (Newton), or from
  the straight rod by 10 load steps (continuation); the steepest descent starts 0.01 rad off the branch's angle.
  The iterative methods are therefore given a near start; the closed form needs none and returns every branch.
- Timed on one thread; \`bench_core\` (Google Benchmark) measures the core entry points separately.

EOF
  sed -n '/^### Targets/,/^### Load/p' "$TMP/error_vs_runtime.md" | sed '$d' | sed 's/^### Targets/## Targets against measured (error_vs_runtime)/'
  if [ "$HAVE_BENCH_CORE" = 1 ]; then
    echo
    echo "The same entry points timed by \`bench_core\` (Google Benchmark, median of the repetitions, ratios to"
    echo "\`solveWrench/paper\` and to 64 \`std::sin\` calls as a machine yardstick, all from the same run):"
    echo
    echo '```'
    sed -n '/^Ratios to the baseline/,$p' "$TMP/bench_core.txt"
    echo '```'
    onems_section
    chart17_section
  fi
  cat <<EOF

## Plots

Error against median run time per method and load (log-log; dashed: 1e-9 L). Each curve is one method with its
setting varied (N, tolerance, iteration cap); the closed-form solve is a single point.

![error against run time](images/perf_error_vs_runtime.png)

Cost growth: time against the number of turns (fixed wrench of the \`paper\` load, L grown; the sampled and
discretised methods keep their points per turn) and against N (load \`paper\`).

![cost growth](images/perf_cost_growth.png)

## Results

Data: [data/perf_error_vs_runtime.csv](data/perf_error_vs_runtime.csv),
[data/perf_cost_growth.csv](data/perf_cost_growth.csv).

EOF
  sed -n '/^### Summary/,/^### Targets/p' "$TMP/error_vs_runtime.md" | sed '$d'
  sed -n '/^### Load/,$p' "$TMP/error_vs_runtime.md"
  if [ "$HAVE_BENCH_CORE" = 1 ]; then
    cat <<EOF

## Micro-benchmarks (bench_core)

Full output of \`bench_core ${BC[*]} --benchmark_report_aggregates_only=true\`:

\`\`\`
EOF
    sed '/^Ratios to the baseline/,$d' "$TMP/bench_core.txt"
    echo '```'
  fi
} > "$MD"
log "wrote $MD, $DOCS/images/perf_{error_vs_runtime,cost_growth}.png, $DOCS/data/perf_*.csv"
