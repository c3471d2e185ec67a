#!/bin/bash
# Where a lockstep tick's time goes: py-spy (pip install py-spy; not a requirement) samples each process of a
# 4-trial lockstep Jump campaign for 20 s of its steady state (from 15 s after the start; on-CPU samples only,
# 100 Hz), then prints each process's share of a core and the functions it spends it in. The trials' recorder
# is a new process each trial: the one running at 15 s is sampled while it lives.
#   bash scripts/profile_lockstep.sh [CAMPAIGN FLAGS, e.g. --estimator or --sensors-between-ticks]
set -euo pipefail
cd "$(dirname "$0")/.."
. ./env.sh
out=$(mktemp -d)
install/efgcl_tools/lib/efgcl_tools/campaign --task jump --trials 4 --gaps config/campaign/default.yaml "$@" \
    --out "$out/campaign" > "$out/campaign.log" 2>&1 &
run=$!
sleep 15
for name in sim_bridge policy_node state_estimator mcap_recorder; do
  pid=$(pgrep -P "$run" -f "lib/efgcl_[a-z_]*/$name" | head -1 || true)
  if [ -n "$pid" ]; then
    py-spy record --format raw --rate 100 --duration 20 --nonblocking -o "$out/$name.txt" --pid "$pid" > /dev/null 2>&1 &
  fi
done
wait $run || true
sleep 3
python3 - "$out"/*.txt <<'PY'
import collections, re, sys
for path in sys.argv[1:]:
    total, own = 0, collections.Counter()
    for line in open(path):
        stack, _, n = line.rstrip().rpartition(" ")
        total += int(n)
        m = re.match(r"(.*) \((.*):(\d+)\)", stack.split(";")[-1])
        own[f"{m.group(1)} ({m.group(2).split('/')[-1]})" if m else stack.split(";")[-1]] += int(n)
    name = path.rsplit("/", 1)[-1][:-4]
    print(f"{name}: {total / 20:.0f} % of a core")
    for f, n in own.most_common(5):
        print(f"  {100 * n / total:5.1f} %  {f}")
    print(f"RESULT profile_{name}_core_pct={total / 20:.0f}")
PY
