#!/usr/bin/env bash
# clang-tidy over the project's sources with the committed .clang-tidy; fails on any warning.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
files=$(git ls-files 'model/*.cpp' 'solvers/*.cpp' 'cli/*.cpp' 'study/*.cpp')
out=$(clang-tidy -p "$build" --quiet $files 2>/dev/null || true)
warnings=$(printf '%s\n' "$out" | grep -E "^/.*(warning|error):" || true)
if [ -n "$warnings" ]; then
  printf '%s\n' "$out"
  echo "clang-tidy: $(printf '%s\n' "$warnings" | wc -l) findings"
  exit 1
fi
echo "clang-tidy: clean ($(echo $files | wc -w) files)"
