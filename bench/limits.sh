#!/usr/bin/env bash
# Requested against actual stop time and peak RSS, per solver, on instances hard enough
# that every solver runs into its limit. A benchmark (README's "Limits that hold" table),
# not a test: wall times on a shared machine vary.
#   bash bench/limits.sh [BUILD_DIR]     (default build; writes a Markdown table to stdout)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
platoon="$build/platoon"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$platoon" generate --network paper --vehicles 64 --alpha 1500 --seed 10 > "$work/n64.json"
"$platoon" generate --network random --nodes 10000 --vehicles 100000 --alpha 86400 --seed 1 > "$work/day.json"

# One solve under /usr/bin/time: prints "| label | requested | solver's seconds | wall s | peak MiB | status |"
# (the solver's own clock starts once the file is read; the wall time includes reading it).
run() {
  local label=$1 requested=$2 file=$3
  shift 3
  local out="$work/out.json" times="$work/time.txt"
  /usr/bin/time -f "%e %M" -o "$times" "$platoon" solve "$file" "$@" > "$out" || true
  read -r wall kib < <(tail -n 1 "$times")
  local status
  local report
  report=$(python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print('%.2f s | %s' % (d['stats']['seconds'], d['status'] + (' (' + d['stopped_by'] + ')' if 'stopped_by' in d else '')))" "$out")
  local seconds=${report%% |*} status=${report#*| }
  printf '| %s | %s | %s | %s s | %d MiB | %s |\n' "$label" "$requested" "$seconds" "$wall" "$((kib / 1024))" "$status"
}

echo "| solver (instance) | requested | solver stopped after | process wall time | peak RSS | status |"
echo "|---|---|---|---|---|---|"
for t in 2 10; do
  run "optimum, dp (N = 64)" "--time-limit $t" "$work/n64.json" --solver optimum --engine dp --time-limit "$t"
  # The envelope model proves this W* in 0.2 s: the weak model is the one that meets the limit.
  run "optimum, milp indicator (N = 64)" "--time-limit $t" "$work/n64.json" --solver optimum --engine milp \
    --formulation indicator --time-limit "$t"
  run "potential-max, milp (N = 64)" "--time-limit $t" "$work/n64.json" --solver potential-max --engine milp --time-limit "$t"
  run "enumerate (N = 64)" "--time-limit $t" "$work/n64.json" --solver enumerate --time-limit "$t"
done
run "best-response (100,000 vehicles)" "--time-limit 1" "$work/day.json" --time-limit 1
run "cooperative-local (100,000 vehicles)" "--time-limit 1" "$work/day.json" --solver cooperative-local --time-limit 1
for m in 200 400; do
  run "optimum, dp (N = 64)" "--memory-limit $m" "$work/n64.json" --solver optimum --engine dp --memory-limit "$m"
done
run "best-response (100,000 vehicles)" "--memory-limit 250" "$work/day.json" --memory-limit 250
