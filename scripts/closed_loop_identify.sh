#!/usr/bin/env bash
# Step 3 of the closed loop (results/closed_loop.md): the recordings of scripts/closed_loop_record.sh stripped of
# every /sim/* topic (what a real robot records), then `identify` on them. The PyBullet driver's joints have no
# rotor inertia, so that term is left out. Usage: scripts/closed_loop_identify.sh REC_DIR OUT_DIR   (. ./env.sh first)
set -euo pipefail
rec="$1"; out="$2"
mkdir -p "$out/bags"
python3 - "$rec" "$out/bags" <<'PY'
import sys
from pathlib import Path
from efgcl_recording.mcap_io import copy_recording, without_sim
rec, dst = Path(sys.argv[1]), Path(sys.argv[2])
for bag in sorted(rec.glob("*/bags/trial_*.mcap")):
    copy_recording(str(bag), str(dst / f"{bag.parent.parent.name}_{bag.name}"), without_sim)
    print("stripped", bag)
PY
install/efgcl_tools/lib/efgcl_tools/identify "$out"/bags/*.mcap --out "$out/identified" --pd-rate 1000 --jobs 1 \
  --terms motor_strength,motor_no_load_speed,mass_scale,payload_mass,friction_scale,joint_friction_scale,command_latency \
  --force
