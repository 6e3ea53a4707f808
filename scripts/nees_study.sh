#!/usr/bin/env bash
# Monte Carlo consistency study of the sliding window (docs/vio.md): simulates N flights of
# one scenario (seeds 1..N), runs a pipeline config on each with the window's covariances
# on (backend.window.covariance) and the gauge prior tight, and prints the keyframes' NEES
# against the ground truth:
#   - per seed: keyframe ATE, mean NEES of pose (ideal 6), position, rotation (3 each),
#     velocity (3), largest tilt error;
#   - over seeds: the average NEES (ANEES) in 1 s bins (one keyframe per seed and bin) with
#     the two-sided 95 % chi-square band for N seeds, and the fraction of bins inside it.
# Usage: scripts/nees_study.sh --out DIR [--seeds N] [--scenario YAML] [--duration S]
#                              [--config PIPELINE.yaml] [--flights DIR] [--perch BIN]
# Defaults: 20 seeds of configs/sim/survey.yaml for 40 s, configs/vio.yaml, flights in
# DIR (--flights: shared between studies of the same scenario), build/bin/perch.
# Finished seeds (run_N/report.json present) and existing flights are not recomputed.
set -euo pipefail
cd "$(dirname "$0")/.."

out="" flights="" seeds=20 scenario=configs/sim/survey.yaml duration=40 config=configs/vio.yaml
perch=build/bin/perch
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --flights) flights="$2"; shift 2 ;;
    --perch) perch="$2"; shift 2 ;;
    *) echo "nees_study: unknown argument $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "nees_study: --out DIR is required" >&2; exit 2; }
[ -x "$perch" ] || { echo "nees_study: $perch not found; build first (scripts/build.sh)" >&2; exit 2; }
flights="${flights:-$out}"
mkdir -p "$out" "$flights"

# The study's overrides of the given config: covariances on, no map, and a gauge prior far
# tighter than the errors studied, so the covariances are relative to the first keyframe.
overrides=(--set run.build_map=false --set backend.window.covariance=true
  --set backend.factors.priors.position_sigma_m=1.0e-5
  --set backend.factors.priors.yaw_sigma_rad=1.0e-5)
# Whether the config or a file it extends turns the gyro on.
uses_gyro() {
  local file=$1 base
  while [ -n "$file" ]; do
    grep -q 'gyro_rotation_prior: true' "$file" && return 0
    base=$(sed -n 's/^extends: *//p' "$file")
    [ -n "$base" ] || return 1
    file="$(dirname "$file")/$base"
  done
  return 1
}
if ! uses_gyro "$config"; then  # vision only: tilt is gauge too
  overrides+=(--set backend.factors.priors.roll_pitch_sigma_rad=1.0e-5)
fi
printf '%s\n' "# $config with: ${overrides[*]}" > "$out/pipeline_overrides.txt"

for seed in $(seq 1 "$seeds"); do
  flight="$flights/flight_$seed" run="$out/run_$seed"
  [ -f "$run/report.json" ] && continue
  echo "nees_study: seed $seed of $seeds" >&2
  [ -f "$flight/mav0/state_groundtruth_estimate0/data.csv" ] ||
    "$perch" simulate --config "$scenario" --duration "$duration" --seed "$seed" --out "$flight" \
      --force --quiet > /dev/null
  "$perch" run --dataset "$flight" --config "$config" "${overrides[@]}" --out "$run" --force \
    --quiet > "$out/run_$seed.log"
done

echo "# NEES study: $seeds seeds of $scenario ($duration s), $config"
echo
echo "| seed | keyframe ATE mm | NEES pose | position | rotation | velocity | max tilt error deg |"
echo "|---|---|---|---|---|---|---|"
for seed in $(seq 1 "$seeds"); do
  run="$out/run_$seed"
  ate=$(grep -m1 -A2 '"keyframes": {' "$run/report.json" | grep -o '"ate_translation_rmse_m": [0-9.e-]*' |
        awk '{printf "%.1f", 1e3 * $2}')
  awk -F, -v seed="$seed" -v ate="$ate" '!/^#/ {
      n++; p += $2; pos += $3; rot += $4; v += $5; if ($8 > tilt) tilt = $8 }
    END { printf "| %d | %s | %.2f | %.2f | %.2f | %.2f | %.3f |\n", seed, ate, p / n, pos / n,
                 rot / n, v / n, tilt }' "$run/keyframe_nees.csv"
done
echo

# ANEES per 1 s bin: each seed's first keyframe in the bin; band by Wilson-Hilferty.
for seed in $(seq 1 "$seeds"); do
  awk -F, -v seed="$seed" '!/^#/ { bin = int($1 / 1e9); if (!(bin in seen)) {
      seen[bin] = 1; print bin, $2, $5 } }' "$out/run_$seed/keyframe_nees.csv"
done | awk -v seeds="$seeds" '
  function chi2(k, z) { return k * (1 - 2 / (9 * k) + z * sqrt(2 / (9 * k))) ^ 3 }
  { n[$1]++; pose[$1] += $2; vel[$1] += $3; if ($3 == "nan") visual_only = 1 }
  END {
    for (bin in n) {
      if (n[bin] < seeds) continue;
      bins++; p = pose[bin] / n[bin]; v = vel[bin] / n[bin]; mp += p; mv += v
      if (p >= chi2(6 * seeds, -1.959964) / seeds && p <= chi2(6 * seeds, 1.959964) / seeds) ip++
      if (v >= chi2(3 * seeds, -1.959964) / seeds && v <= chi2(3 * seeds, 1.959964) / seeds) iv++
    }
    if (bins == 0) { print "no 1 s bin has a keyframe of every seed"; exit }
    printf "ANEES over %d bins of 1 s (every seed present):\n", bins
    printf "- pose: mean %.2f (ideal 6), 95 %% band [%.2f, %.2f], %d of %d bins inside\n",
           mp / bins, chi2(6 * seeds, -1.959964) / seeds, chi2(6 * seeds, 1.959964) / seeds, ip, bins
    if (visual_only) exit  # no velocity covariance
    printf "- velocity: mean %.2f (ideal 3), 95 %% band [%.2f, %.2f], %d of %d bins inside\n",
           mv / bins, chi2(3 * seeds, -1.959964) / seeds, chi2(3 * seeds, 1.959964) / seeds, iv, bins
  }'
