# Backflip's actuator-aware fine-tune, session 23 (results/actuators.md): backflip_finetune_v2.yaml over the union of
# the ranges its students were trained across: session 15's line (30-80 rad/s) and the closed loop's untold terms
# (results/closed_loop/untold.yaml: payload to 1.9 kg, joint friction 0-2.5x), strength 0.88-1.1, mass 0.9-1.12x
task: backflip
method: efgcl
seed: 0
max_iterations: 1000000
wall_budget_s: 10000000
threads: 1
env:
  num_envs: 512
  action_scale: 0.5
  action_clip: 3.0
  randomization:
    friction:
    - 0.6
    - 1.4
    mass:
    - 0.9
    - 1.12
    kp:
    - 0.95
    - 1.05
    kd:
    - 0.95
    - 1.05
    motor_strength:
    - 0.88
    - 1.1
    joint_pos_noise: 0.01
    joint_vel_noise: 0.2
    gyro_noise: 0.05
    gyro_bias: 0.02
    motor_no_load_speed:
    - 30.0
    - 80.0
    command_latency:
    - 0.0
    - 0.02
    joint_friction:
    - 0.0
    - 2.5
    payload_mass:
    - 0.0
    - 1.9
  actuator: driver
  physics_rate_hz: 1000.0
curriculum:
  zeta: 0.6
  eps: 0.01
  min_episodes: 64
runner:
  num_steps_per_env: 24
  save_interval: 10
  obs_groups:
    actor:
    - policy
    - privileged
    critic:
    - policy
    - privileged
  actor:
    class_name: MLPModel
    hidden_dims:
    - 256
    - 128
    - 64
    activation: elu
    obs_normalization: true
    distribution_cfg:
      class_name: GaussianDistribution
      init_std: 0.5
  critic:
    class_name: MLPModel
    hidden_dims:
    - 256
    - 128
    - 64
    activation: elu
    obs_normalization: true
  algorithm:
    class_name: PPO
    learning_rate: 0.001
    num_learning_epochs: 5
    num_mini_batches: 4
    clip_param: 0.2
    gamma: 0.99
    lam: 0.95
    value_loss_coef: 1.0
    entropy_coef: 0.005
    max_grad_norm: 1.0
    schedule: adaptive
    desired_kl: 0.01
assist:
  auto_magnitude: true
  scale: 1.7715
  calibration:
    scale: 1.7714658471526714
    lo: 0.25
    hi: 4.0
    points: 12
    reps: 8
    seed: 0
    last_sweep:
      scale:
      - 1.7531
      - 1.7568
      - 1.7604
      - 1.7641
      - 1.7678
      - 1.7715
      - 1.7752
      - 1.7789
      - 1.7826
      - 1.7863
      - 1.79
      - 1.7937
      x:
      - 6.0955
      - 6.1632
      - 5.9447
      - 6.1459
      - 6.1504
      - 6.3548
      - 6.1228
      - 6.1483
      - 6.4565
      - 6.4402
      - 6.5261
      - 6.3561
      margin:
      - -0.1877
      - -0.12
      - -0.3385
      - -0.1372
      - -0.1328
      - 0.0716
      - -0.1604
      - -0.1349
      - 0.1733
      - 0.157
      - 0.2429
      - 0.0729
      fell:
      - 0.75
      - 0.5
      - 0.625
      - 0.625
      - 0.375
      - 0.375
      - 0.625
      - 0.375
      - 0.625
      - 0.75
      - 0.625
      - 0.625
