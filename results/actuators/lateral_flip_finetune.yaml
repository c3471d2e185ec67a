# Lateral-flip's actuator-aware fine-tune (issue 34, results/actuators.md): the committed teacher's own config
# (policies/lateral_flip_teacher.pt) with the drivers' actuators at 1 kHz, their latency in s, a torque-speed line
# over 30-80 rad/s, and the default campaign's payload and joint friction, over the transfer randomisation
task: lateral_flip
method: efgcl
seed: 0
max_iterations: 1000000
wall_budget_s: 10000000
threads: 1
env:
  num_envs: 512
  action_scale: 0.5
  action_clip: 3.0
  actuator: driver
  physics_rate_hz: 1000.0
  randomization:
    friction:
    - 0.6
    - 1.4
    mass:
    - 0.9
    - 1.1
    kp:
    - 0.95
    - 1.05
    kd:
    - 0.95
    - 1.05
    motor_strength:
    - 0.9
    - 1.1
    command_latency:
    - 0.0
    - 0.02
    joint_pos_noise: 0.01
    joint_vel_noise: 0.2
    gyro_noise: 0.05
    gyro_bias: 0.02
    motor_no_load_speed:
    - 30.0
    - 80.0
    joint_friction:
    - 0.5
    - 2.0
    payload_mass:
    - 0.0
    - 0.5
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
  multi_gpu: null
