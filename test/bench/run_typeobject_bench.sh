#!/usr/bin/env bash
# Runs bench_msg_construct (plain types) and bench_msg_construct_typeobject (fastddsgen -typeobject)
# on this machine and prints the per-benchmark time ratio typeobject / plain.
# Usage: test/bench/run_typeobject_bench.sh [BUILD_DIR]
set -euo pipefail
build=${1:-build}
cmake --build "$build" --target bench_msg_construct bench_msg_construct_typeobject >/dev/null
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for v in plain typeobject; do
  exe="$build/bin/bench_msg_construct"; [[ $v == typeobject ]] && exe+="_typeobject"
  "$exe" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_format=json \
    --benchmark_out="$tmp/$v.json" >/dev/null
done
python3 - "$tmp/plain.json" "$tmp/typeobject.json" <<'PY'
import json, sys
def medians(path):
    return {b["run_name"]: b["real_time"] for b in json.load(open(path))["benchmarks"]
            if b.get("aggregate_name") == "median"}
plain, typeobject = medians(sys.argv[1]), medians(sys.argv[2])
print(f"{'benchmark':42s} {'plain ns':>10s} {'typeobject ns':>14s} {'ratio':>7s}")
for name, t in plain.items():
    print(f"{name:42s} {t:10.1f} {typeobject[name]:14.1f} {typeobject[name] / t:7.2f}")
PY
