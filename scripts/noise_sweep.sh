#!/usr/bin/env bash
# The sensor-noise sweep of issue 8 (docs/results.md, "Where fusion helps"): lab_ranging_points with one noise
# figure of the simulator scaled at a time (depth RMS k, LiDAR far accuracy, gyro noise density), each run with
# each of the weight rules in MODES (default: the component's default inverse_error and the graphs'
# object_noise_model); prints one table of the mean distance errors beyond 30 cm
# (summary.json range_err_cm.<mode>.beyond_30cm) per run.
#   [MODES="inverse_error noise_model object_noise_model"] scripts/noise_sweep.sh [BUILD_DIR] [OUT_DIR]
#   (defaults: build, eval/noise_sweep)
set -euo pipefail
build=${1:-build}
out=${2:-eval/noise_sweep}
corn="$build/bin/corn"
[ -x "$corn" ] || { echo "noise_sweep: $corn not found (build first: make build)" >&2; exit 2; }
python=/usr/bin/python3   # Debian's interpreter (json only)
runs=()
for k in 0.005 0.01 0.02; do runs+=("depth_rms_k_per_m:=$k"); done
for a in 0.01 0.04 0.08; do runs+=("lidar_far_accuracy_m:=$a"); done
for g in 0.0024 0.024; do runs+=("gyro_noise_density:=$g"); done
mkdir -p "$out"
printf '| setting | weights | fused [cm] | LiDAR-only [cm] | depth-only [cm] |\n|---|---|---:|---:|---:|\n'
for r in "${runs[@]}"; do
  for mode in ${MODES:-inverse_error object_noise_model}; do
    dir="$out/${r//:=/_}_$mode"
    "$corn" eval lab_ranging_points "$r" "fusion_mode:=$mode" --out "$dir" > "$dir.log" 2>&1 || {
      mkdir -p "$out"; echo "noise_sweep: corn eval failed for $r $mode (log: $dir.log)" >&2; exit 1; }
    "$python" - "$dir/summary.json" "$r" "$mode" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["range_err_cm"]
f = lambda m: "%.2f" % s[m]["beyond_30cm"] if s[m]["beyond_30cm"] is not None else "–"
print("| %s | %s | %s | %s | %s |" % (sys.argv[2], sys.argv[3], f("fused"), f("lidar"), f("depth")))
PY
  done
done
