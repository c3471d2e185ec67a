#!/usr/bin/env bash
# Step 2 of the closed loop (results/closed_loop.md): recordings on "the robot" (config/closed_loop/robot.yaml,
# the PyBullet driver), one Jump and two Backflips by the committed students, each trial's bag kept.
# Usage: scripts/closed_loop_record.sh OUT_DIR [DOMAIN]   (. ./env.sh first)
set -euo pipefail
campaign=install/efgcl_tools/lib/efgcl_tools/campaign
out="$1"; domain="${2:-231}"
mkdir -p "$out"
"$campaign" --task jump --policy policies/jump_student.pt --trials 1 --gaps config/closed_loop/robot.yaml \
  --driver bullet --record --sensors-between-ticks --min-success 0 --seed 7 --out "$out/jump" --domain "$domain" --force
"$campaign" --task backflip --policy policies/backflip_student.pt --trials 2 --gaps config/closed_loop/robot.yaml \
  --driver bullet --record --sensors-between-ticks --min-success 0 --seed 7 --out "$out/backflip" --domain "$domain" --force
