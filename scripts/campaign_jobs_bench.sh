#!/usr/bin/env bash
# A 20-trial Jump campaign serially, with --jobs 2, and with --jobs 2 --runner ray, one after the other; the wall
# times, their ratios to serial, and scripts/same_trials.py of serial against each. Ends with RESULT lines.
#     bash scripts/campaign_jobs_bench.sh [TRIALS] [DOMAIN]
set -uo pipefail
cd "$(dirname "$0")/.."
. ./env.sh
trials=${1:-20}
domain=${2:-220}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
campaign=install/efgcl_tools/lib/efgcl_tools/campaign
declare -A wall
for mode in serial jobs ray; do
  case $mode in serial) extra=();; jobs) extra=(--jobs 2);; ray) extra=(--jobs 2 --runner ray);; esac
  start=$(date +%s.%N)
  "$campaign" --task jump --trials "$trials" --gaps config/campaign/default.yaml --seed 0 --out "$out/$mode" \
    --domain "$domain" "${extra[@]}" > "$out/$mode.log" 2>&1 || { echo "$mode failed:"; tail -5 "$out/$mode.log"; }
  wall[$mode]=$(echo "$(date +%s.%N) - $start" | bc)
  echo "$mode: ${wall[$mode]} s, $(tail -1 "$out/$mode.log")"
done
for mode in jobs ray; do
  python scripts/same_trials.py "$out/serial/summary.json" "$out/$mode/summary.json" | sed "s/^RESULT /RESULT ${mode}_/"
  echo "RESULT campaign_${mode}_wall_ratio=$(echo "scale=3; ${wall[$mode]} / ${wall[serial]}" | bc)"
done
