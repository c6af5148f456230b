#!/usr/bin/env bash
# clang-tidy over the project's sources with the committed .clang-tidy; fails on any
# warning, when clang-tidy is missing, and when it exits non-zero (a file it cannot parse,
# a bad config) — never "clean" without having looked.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
tidy=${CLANG_TIDY:-clang-tidy}
if ! command -v "$tidy" > /dev/null; then
  echo "clang-tidy: $tidy not found (scripts/install-deps.sh installs clang-tidy)" >&2
  exit 1
fi
if [ ! -f "$build/compile_commands.json" ]; then
  echo "clang-tidy: $build/compile_commands.json missing (configure the build first)" >&2
  exit 1
fi
mapfile -t files < <(git ls-files 'model/*.cpp' 'solvers/*.cpp' 'cli/*.cpp' 'study/*.cpp' 'python/*.cpp')
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
"$tidy" -p "$build" --quiet "${files[@]}" > "$log" 2>&1 || status=$?
warnings=$(grep -E "^/.*(warning|error):" "$log" || true)
if [ -n "$warnings" ] || [ "$status" -ne 0 ]; then
  cat "$log"
  echo "clang-tidy: $(printf '%s' "$warnings" | grep -c . || true) findings, exit status $status"
  exit 1
fi
echo "clang-tidy: clean (${#files[@]} files)"
