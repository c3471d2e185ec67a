# Backflip assist-design ablation (seed 0): magnitude on the front scapulae, application link and
# window at the calibrated 310 N. `study config/studies/backflip_ablation.yaml`
task: backflip
out: runs/ablation_backflip
iterations: 800
budget_s: 2400
seeds: [0]
set:
  method: efgcl
  early_stop: {success_rate: 0.8, iterations: 10}
eval: {every: 20, episodes: 100, final_episodes: 200, seed: 999, threshold: 0.8}
variants:          # 175 N and 310 N reuse the Backflip study's three seeds: their spread is the yardstick for the one-seed rows
  scapula_100N: {set: {assist.force_z: 100}}
  scapula_140N: {set: {assist.force_z: 140}}
  scapula_175N: {out: runs/compare_backflip, run_name: efgcl_paper, seeds: [0, 1, 2]}   # the paper's setting
  scapula_210N: {set: {assist.force_z: 210}}
  scapula_250N: {set: {assist.force_z: 250}}
  scapula_310N_auto: {out: runs/compare_backflip, run_name: efgcl_auto, set: {assist.auto_magnitude: true}, seeds: [0, 1, 2]}
  thigh_310N: {set: {assist.force_z: 310, assist.links: [FL_thigh, FR_thigh]}}
  calf_310N: {set: {assist.force_z: 310, assist.links: [FL_calf, FR_calf]}}
  scapula_310N_window_1.05: {set: {assist.force_z: 310, assist.window: [1.0, 1.05]}}
