#!/usr/bin/env bash
# Set-up and the whole test suite: installs dependencies, builds, runs every test.
# Tests labelled `data` read ../shared/data (or $PERCH_SHARED_DATA) and skip with a
# message when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "${PERCH_JOBS:-2}" --timeout 600
