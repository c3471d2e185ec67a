#!/usr/bin/env bash
# 50-trial lockstep campaigns of a Backflip student on both engines, with the default gaps and with a 40 rad/s
# torque-speed line (results/actuators.md). Usage: scripts/actuator_campaigns.sh STUDENT OUT_DIR [DOMAIN]
set -euo pipefail
campaign=install/efgcl_tools/lib/efgcl_tools/campaign  # (. ./env.sh first)
student="$1"; out="$2"; domain="${3:-230}"
mkdir -p "$out"
for driver in mujoco bullet; do
  for gaps in default noload40; do
    extra=(); [ "$gaps" = noload40 ] && extra=(--gap-set motor_no_load_speed=40)
    name="${driver}_1000hz_backflip_${gaps}"
    start=$(date +%s)
    "$campaign" --task backflip --policy "$student" --trials 50 --gaps config/campaign/default.yaml "${extra[@]}" \
      --driver "$driver" --out "$out/$name" --domain "$domain" --force > "$out/$name.log" 2>&1 || true
    echo "$name: $(tail -1 "$out/$name.log") ($(( $(date +%s) - start )) s)"
  done
done
