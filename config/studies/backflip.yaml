# Backflip: EFGCL vs plain PPO, the paper's hand-set assist vs the automatic magnitude,
# and the margin curriculum schedule (beyond the paper). `study config/studies/backflip.yaml`
task: backflip
out: runs/compare_backflip
iterations: 800          # the same budget for every run (600 was too few: EFGCL at 10 % assist-off at 600)
budget_s: 2400
seeds: [0, 1, 2]
set:
  early_stop: {success_rate: 0.8, iterations: 10}   # saves compute; the assist-off evaluation judges
eval: {every: 20, episodes: 100, final_episodes: 200, seed: 999, threshold: 0.8}
variants:
  efgcl_auto:            # assist magnitude calibrated from the target: 175 N x 1.771 = 310 N
    set: {method: efgcl, assist.auto_magnitude: true}
  baseline:              # plain PPO, same config and seeds, no assist
    set: {method: baseline}
  efgcl_auto_margin:     # the same, with the margin schedule instead of the paper's floor
    set: {method: efgcl, assist.auto_magnitude: true, curriculum.schedule: margin}
  efgcl_paper:           # the paper's 175 N on each front scapula, the same seeds as efgcl_auto
    set: {method: efgcl}
