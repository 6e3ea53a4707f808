#!/usr/bin/env bash
# Builds the libFuzzer targets (tools/fuzz/) with clang, AddressSanitizer and
# UndefinedBehaviorSanitizer in build-fuzz/, seeds each corpus from the shared data and
# the shipped configs, and runs each target for PERCH_FUZZ_RUNS inputs (default 1e6).
# Not part of CI. Findings (crash-*, leak-*, timeout-*) land in build-fuzz/findings/.
# Usage: scripts/fuzz.sh [TARGET...]   (default: every target)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${PERCH_FUZZ_RUNS:-1000000}
jobs=${PERCH_JOBS:-2}
data=${PERCH_SHARED_DATA:-../shared/data}
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(trajectory_fuzz euroc_tables_fuzz sensor_yaml_fuzz point_cloud_fuzz config_yaml_fuzz
    measurements_fuzz)
fi

bash scripts/install_deps.sh  # configure needs the vendored three.js
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer" \
  -DPERCH_BUILD_TESTS=OFF -DPERCH_BUILD_BENCHMARKS=OFF -DPERCH_BUILD_FUZZERS=ON >/dev/null
cmake --build build-fuzz -j"$jobs" --target "${targets[@]}"

# Seeds: the first 4 kB of real files of each kind (libFuzzer's default -max_len).
seed() {  # seed TARGET FILE...
  mkdir -p "build-fuzz/seeds/$1"
  local target=$1 file
  shift
  for file in "$@"; do
    [ -f "$file" ] || continue
    head -c 4096 "$file" >"build-fuzz/seeds/$target/$(echo "$file" | tr '/' '_')"
  done
}
euroc=$data/euroc/V1_01_easy_micro/mav0
seed trajectory_fuzz "$data"/trajectories/kitti00/*.txt "$euroc"/state_groundtruth_estimate0/data.csv
seed euroc_tables_fuzz "$euroc"/imu0/data.csv "$euroc"/cam0/data.csv \
  "$euroc"/state_groundtruth_estimate0/data.csv
seed sensor_yaml_fuzz "$euroc"/cam0/sensor.yaml "$euroc"/imu0/sensor.yaml
seed point_cloud_fuzz "$data"/icp/kitti_like_scan_pair/*.pcd
seed config_yaml_fuzz configs/*.yaml configs/sim/*.yaml
printf 'ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n4 5 6\n' \
  >build-fuzz/seeds/point_cloud_fuzz/ascii.ply
# A TUM file: perch's own trajectory format.
printf '# t x y z qx qy qz qw\n1.0 0 0 0 0 0 0 1\n1.05 0.1 0 0 0 0 0.0499792 0.9987503\n' \
  >build-fuzz/seeds/trajectory_fuzz/tum.txt

# Recorded measurements (tools/recorded_measurements.h): an empty file of version 1.
mkdir -p build-fuzz/seeds/measurements_fuzz
printf 'perchkfs\002\000\000\000\000\000\000\000' >build-fuzz/seeds/measurements_fuzz/empty.bin

mkdir -p build-fuzz/findings
for target in "${targets[@]}"; do
  mkdir -p "build-fuzz/corpus/$target"
  log=build-fuzz/findings/$target.log
  echo "== $target: $runs runs (log: $log)"
  if ! "build-fuzz/fuzz/$target" -runs="$runs" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="build-fuzz/findings/$target-" -print_final_stats=1 \
    "build-fuzz/corpus/$target" "build-fuzz/seeds/$target" >"$log" 2>&1; then
    tail -n 60 "$log"
    echo "$target: FAILED (input saved under build-fuzz/findings/)"
    exit 1
  fi
  grep -E '^(Done|stat::number_of_executed_units|stat::peak_rss_mb)' "$log"
done
