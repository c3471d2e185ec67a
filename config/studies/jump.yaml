# Jump: EFGCL vs plain PPO, 3 seeds, the same 300-iteration budget (what `compare_methods` runs).
# `study config/studies/jump.yaml` or `compare_methods --task jump --seeds 0 1 2 --iterations 300 --budget 900`
task: jump
out: runs/compare_jump
iterations: 300
budget_s: 900
seeds: [0, 1, 2]
# assist off, 128 episodes on every 10th checkpoint; iterations to 60 % (the paper's figure) and to 90 %
eval: {every: 10, episodes: 128, final_episodes: 128, seed: 999, threshold: 0.6, extra_thresholds: [0.9]}
variants:
  efgcl: {set: {method: efgcl}}
  baseline: {set: {method: baseline}}
