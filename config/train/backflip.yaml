# Backflip teacher: PPO (rsl_rl) + EFGCL. `method: baseline` is the same run without assist.
base: base.yaml        # the shared settings; the keys below override them
task: backflip
max_iterations: 700
wall_budget_s: 1500    # stop earlier when this much wall time has passed
