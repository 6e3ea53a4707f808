#!/usr/bin/env bash
# Fails when a C++ source is not formatted with the repository's .clang-format.
# Usage: scripts/check_format.sh [--fix]
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(find core factors backend frontend mapping landing sim tools tests \
  -name '*.h' -o -name '*.cc' | sort)
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
else
  clang-format --dry-run --Werror "${files[@]}"
fi
