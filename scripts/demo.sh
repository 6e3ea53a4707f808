#!/usr/bin/env bash
# Set-up and the main job: installs dependencies, builds, simulates the default survey
# flight (configs/sim/survey.yaml, 90 s over a 60 x 60 m scene) and runs the visual-inertial
# pipeline (configs/vio.yaml) on it, printing the metrics; outputs in runs/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/build.sh
build/bin/perch simulate --config configs/sim/survey.yaml --out runs/demo/survey --force
build/bin/perch run --dataset runs/demo/survey --config configs/vio.yaml --out runs/demo/vio \
  --force
echo "flight: runs/demo/survey  estimate, report and plots: runs/demo/vio"
