#!/usr/bin/env bash
# 50-trial lockstep campaigns of a student on both engines, with the default gaps and with a 40 rad/s torque-speed
# line (results/actuators.md). Usage: scripts/actuator_campaigns.sh STUDENT OUT_DIR [DOMAIN] [TASK (backflip)]
set -euo pipefail
campaign=install/efgcl_tools/lib/efgcl_tools/campaign  # (. ./env.sh first)
student="$1"; out="$2"; domain="${3:-230}"; task="${4:-backflip}"
mkdir -p "$out"
for driver in mujoco bullet; do
  for gaps in default noload40; do
    extra=(); [ "$gaps" = noload40 ] && extra=(--gap-set motor_no_load_speed=40)
    name="${driver}_1000hz_${task}_${gaps}"
    start=$(date +%s)
    rc=0
    "$campaign" --task "$task" --policy "$student" --trials 50 --gaps config/campaign/default.yaml "${extra[@]}" \
      --driver "$driver" --out "$out/$name" --domain "$domain" --force > "$out/$name.log" 2>&1 || rc=$?
    echo "$name: $(tail -1 "$out/$name.log") ($(( $(date +%s) - start )) s)"
    # 2: the campaign refused its input (one line, above): the other three would refuse it too
    [ "$rc" -eq 2 ] && exit 2
  done
done
