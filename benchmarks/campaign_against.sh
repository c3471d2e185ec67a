#!/usr/bin/env bash
# A 20-trial Jump campaign of this checkout and of another (its own install), serially and with --jobs 2,
# alternating, ROUNDS times: each run's wall time, the medians, their ratios, and scripts/same_trials.py of
# every run against this checkout's first serial run (the same verdicts and metrics, trial by trial).
#     bash benchmarks/campaign_against.sh OTHER_CHECKOUT [ROUNDS] [TRIALS]
# Ends with RESULT lines. Nothing else should run meanwhile: both sides share the machine's two cores.
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
other=$(cd "${1:?usage: campaign_against.sh OTHER_CHECKOUT [ROUNDS] [TRIALS]}" && pwd) || exit 2
rounds=${2:-2}
trials=${3:-20}
[ -x "$other/install/efgcl_tools/lib/efgcl_tools/campaign" ] || { echo "$other has no install (scripts/setup.sh)"; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
declare -A walls
run() {  # checkout label mode round
  local dir=$1 label=$2 mode=$3 r=$4 extra=()
  [ "$mode" = jobs ] && extra=(--jobs 2)
  local start end
  start=$(date +%s.%N)
  (cd "$dir" && . ./env.sh && install/efgcl_tools/lib/efgcl_tools/campaign --task jump --trials "$trials" \
    --gaps config/campaign/default.yaml --seed 0 --out "$out/${label}_${mode}_$r" --domain 220 "${extra[@]}") \
    > "$out/${label}_${mode}_$r.log" 2>&1 || { echo "$label $mode failed:"; tail -3 "$out/${label}_${mode}_$r.log"; }
  end=$(date +%s.%N)
  local wall
  wall=$(echo "$end - $start" | bc)
  walls[${label}_${mode}]+="$wall "
  echo "round $r $label $mode: $wall s, $(tail -1 "$out/${label}_${mode}_$r.log" | cut -c1-60)"
}
for r in $(seq 1 "$rounds"); do
  for label in other this; do
    dir=$here
    [ $label = other ] && dir=$other
    run "$dir" $label serial "$r"
    run "$dir" $label jobs "$r"
  done
done
. "$here/env.sh"
median() { python -c "import statistics, sys; print(round(statistics.median(map(float, sys.argv[1:])), 2))" $1; }
differ=0
for f in "$out"/*_*_*/summary.json; do
  [ "$f" = "$out/this_serial_1/summary.json" ] && continue
  same=$(python "$here/scripts/same_trials.py" "$out/this_serial_1/summary.json" "$f")
  { grep -q "RESULT same_verdicts=$trials$" <<< "$same" && grep -q "RESULT max_metric_difference=0$" <<< "$same"; } \
    || { echo "different verdicts or metrics: $f"; differ=$((differ + 1)); }
done
for key in other_serial other_jobs this_serial this_jobs; do
  echo "RESULT campaign_${key}_wall_s=$(median "${walls[$key]}")"
done
os=$(median "${walls[other_serial]}") oj=$(median "${walls[other_jobs]}")
ts=$(median "${walls[this_serial]}") tj=$(median "${walls[this_jobs]}")
echo "RESULT campaign_serial_speedup=$(echo "scale=3; $os / $ts" | bc)"
echo "RESULT campaign_jobs2_speedup=$(echo "scale=3; $oj / $tj" | bc)"
echo "RESULT campaign_other_jobs2_wall_ratio=$(echo "scale=3; $oj / $os" | bc)"
echo "RESULT campaign_this_jobs2_wall_ratio=$(echo "scale=3; $tj / $ts" | bc)"
echo "RESULT runs_with_different_verdicts=$differ"
