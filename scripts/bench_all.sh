#!/usr/bin/env bash
# Every benchmark of test/bench in one command (docs/performance.md): builds them, runs each in turn on the
# same machine, writes each one's output to OUT_DIR/<name>.txt and prints a summary with the machine line.
#   scripts/bench_all.sh [BUILD_DIR] [OUT_DIR] [--quick]
# BUILD_DIR default build, OUT_DIR default bench_results. --quick: fewer rounds everywhere (~5 min instead of ~15 on
# 2 cores); the ratios every benchmark prints against its in-run baseline are what to compare across machines.
# `make bench-report` runs it. Needs ../shared/data beside the repository (the YOLO, small_gicp benchmarks).
set -euo pipefail

BUILD_DIR=build
OUT_DIR=bench_results
QUICK=0
POSITIONAL=()
for a in "$@"; do
  case "$a" in
    --quick) QUICK=1 ;;
    -h|--help) sed -n 2,7p "$0"; exit 0 ;;
    -*) echo "bench_all.sh: unknown option $a" >&2; exit 2 ;;
    *) POSITIONAL+=("$a") ;;
  esac
done
[ "${#POSITIONAL[@]}" -ge 1 ] && BUILD_DIR=${POSITIONAL[0]}
[ "${#POSITIONAL[@]}" -ge 2 ] && OUT_DIR=${POSITIONAL[1]}
[ "${#POSITIONAL[@]}" -gt 2 ] && { echo "bench_all.sh: too many arguments" >&2; exit 2; }

cd "$(dirname "$0")/.."
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  echo "bench_all.sh: $BUILD_DIR is not a configured build directory (run make build first)" >&2
  exit 2
fi
cmake --build "$BUILD_DIR" --target benchmarks -j "$(nproc)"
mkdir -p "$OUT_DIR"
BIN=$BUILD_DIR/bin

if [ "$QUICK" = 1 ]; then R_SMALL=2; R_MID=3; GBENCH=(--benchmark_min_time=0.05); TRANSPORT=(--quick); else
  R_SMALL=5; R_MID=15; GBENCH=(); TRANSPORT=(); fi

# name | command (run from the repository root)
BENCHES=(
  "typeobject|test/bench/run_typeobject_bench.sh $BUILD_DIR"
  "transport|$BIN/bench_transport ${TRANSPORT[*]:-}"
  "sim_raycast|$BIN/bench_sim_raycast ${GBENCH[*]:-}"
  "sim_sensors|$BIN/bench_sim_sensors ${GBENCH[*]:-}"
  "sim_frame|$BIN/bench_sim_frame $R_SMALL"
  "sim_rig|$BIN/bench_sim_rig $R_SMALL"
  "segmentation|$BIN/bench_segmentation $R_MID"
  "leaf_postprocess|$BIN/bench_leaf_postprocess"
  "projection|$BIN/bench_projection $R_MID"
  "fusion|$BIN/bench_fusion $R_SMALL"
  "stalks|$BIN/bench_stalks $R_SMALL"
  "recording|$BIN/bench_recording $R_SMALL $OUT_DIR"
  "pipeline|$BIN/bench_pipeline"
  "graph|$BIN/bench_graph --frames 20 --warmup 5"
)

machine="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) cores"
echo "bench_all: $(date -u +%F) commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown), $machine" | tee "$OUT_DIR/summary.txt"
failed=0
for entry in "${BENCHES[@]}"; do
  name=${entry%%|*}
  cmd=${entry#*|}
  start=$(date +%s)
  printf '%-18s ' "$name" | tee -a "$OUT_DIR/summary.txt"
  # shellcheck disable=SC2086
  if $cmd >"$OUT_DIR/$name.txt" 2>&1; then status=ok; else status="FAILED ($?)"; failed=1; fi
  printf '%s, %ss, load %s -> %s\n' "$status" "$(( $(date +%s) - start ))" "$(cut -d' ' -f1 /proc/loadavg)" \
    "$OUT_DIR/$name.txt" | tee -a "$OUT_DIR/summary.txt"
done
rm -f "$OUT_DIR"/*.mcap
echo "bench_all: outputs in $OUT_DIR/ (docs/performance.md says which table each one fills)"
exit $failed
