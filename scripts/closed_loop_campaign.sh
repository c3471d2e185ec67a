#!/usr/bin/env bash
# Steps 1 and 5 of the closed loop (results/closed_loop.md): a 50-trial lockstep campaign of a Backflip student on
# "the robot" (config/closed_loop/robot.yaml, the PyBullet driver at 1 kHz PD).
# Usage: scripts/closed_loop_campaign.sh STUDENT OUT_DIR [DOMAIN]   (. ./env.sh first)
set -euo pipefail
student="$1"; out="$2"; domain="${3:-232}"
start=$(date +%s)
install/efgcl_tools/lib/efgcl_tools/campaign --task backflip --policy "$student" --trials 50 \
  --gaps config/closed_loop/robot.yaml --driver bullet --seed 0 --out "$out" --domain "$domain" --force
echo "wall $(( $(date +%s) - start )) s"
