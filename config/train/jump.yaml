# Jump teacher: PPO (rsl_rl) + EFGCL. `method: baseline` is the same run without assist.
base: base.yaml        # the shared settings; the keys below override them
task: jump
max_iterations: 300
wall_budget_s: 900     # stop earlier when this much wall time has passed
