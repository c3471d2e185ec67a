#!/usr/bin/env bash
# Re-record bags/ from the committed students (bags/README.md): each demo in lockstep, its verdict beside it as
# TASK_*.json, and the example compare report. Usage: scripts/record_shipped_bags.sh [DOMAIN (220)]  (. ./env.sh first)
set -euo pipefail
tools=install/efgcl_tools/lib/efgcl_tools
domain="${1:-220}"
record() {  # NAME, then demo's options
  local name="$1"; shift
  local start; start=$(date +%s)
  "$tools/demo" "$@" --bag "bags/$name.mcap" --force --domain "$domain" > "/tmp/record_$name.log" 2>&1 \
    || { echo "$name: demo failed:"; tail -5 "/tmp/record_$name.log"; exit 1; }
  echo "$name: $(grep -m1 -E 'success|verdict' "/tmp/record_$name.log" || true) ($(( $(date +%s) - start )) s)"
}
for task in jump backflip lateral_flip; do
  record "${task}_nominal" --task "$task"
  record "${task}_gap" --task "$task" --gap
done
record backflip_estimator --task backflip --estimator
# compare writes into a new folder, which then replaces the committed report
fresh=$(mktemp -d)
"$tools/compare" bags/jump_nominal.mcap bags/jump_gap.mcap --out "$fresh/report" --target 0.25 \
  --policy policies/jump_student.pt | tail -3
rm -rf bags/report_nominal_vs_gap && mv "$fresh/report" bags/report_nominal_vs_gap && rmdir "$fresh"
