# Lateral-flip: EFGCL (the paper's 300 N) vs plain PPO, and the automatic magnitude.
# `study config/studies/lateral_flip.yaml`
task: lateral_flip
out: runs/compare_lateral_flip
iterations: 500
budget_s: 2400
seeds: [0, 1, 2]
set:
  early_stop: {success_rate: 0.8, iterations: 10}
eval: {every: 20, episodes: 100, final_episodes: 200, seed: 999, threshold: 0.8}
variants:
  efgcl_paper:           # the paper's 300 N on each right scapula
    set: {method: efgcl}
  baseline:
    set: {method: baseline}
  efgcl_auto:            # calibrated: 300 N x 0.882 = 265 N
    set: {method: efgcl, assist.auto_magnitude: true}
  efgcl_paper_margin:
    set: {method: efgcl, curriculum.schedule: margin}
    seeds: [0]
