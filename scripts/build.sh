#!/usr/bin/env bash
# Installs dependencies (idempotent) and builds perch in Release into build/.
# In CI (CI=true) warnings are errors. Extra arguments are passed to cmake configure.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install_deps.sh

werror=OFF
if [ "${CI:-}" = "true" ]; then werror=ON; fi
jobs="${PERCH_JOBS:-2}"

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DPERCH_WERROR="$werror" "$@"
cmake --build build -j "$jobs"
