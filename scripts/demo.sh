#!/usr/bin/env bash
# Set-up and the main job: installs dependencies, builds, and evaluates the bundled
# example estimates against their ground truth (table on the terminal, JSON and a plot in
# runs/demo/). When ../shared/data is present it also summarizes the real EuRoC excerpt.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/build.sh
mkdir -p runs/demo
build/bin/perch eval \
  --gt examples/survey_gt.tum \
  --est examples/survey_vio.tum --label vio \
  --est examples/survey_vo.tum --label vo \
  --align se3 \
  --json runs/demo/eval.json --plot runs/demo/eval.png

euroc=../shared/data/euroc/V1_01_easy_micro
if [ -d "$euroc" ]; then
  build/bin/perch info "$euroc"
fi
echo "outputs: runs/demo/eval.json runs/demo/eval.png"
