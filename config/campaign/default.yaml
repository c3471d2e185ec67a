# The default transfer campaign: bridge gap parameters, each [low, high] (uniform per trial) or a value.
# Inside the students' training randomisation (efgcl_train.distill.transfer_randomization, stated in each
# student's metadata as conventions.nominal_evaluation), plus small amounts of the terms a real robot adds that training does not randomise
# (per-link masses, a payload, IMU mounting tilt, joint friction).
# The terms drawn beyond the students' training randomisation (their artifacts state it): the campaign
# report names them, and a test holds this list to the students' metadata. The payload's mass and the joint
# friction left the list on 2026-12-25: the committed (actuator-aware) students train over both.
beyond_training: [accel_noise, link_mass_spread, payload_offset, imu_tilt, initial_joint_offset]
driver:
  mass_scale: [0.92, 1.08]
  friction_scale: [0.65, 1.3]
  motor_strength: [0.9, 1.08]
  command_latency: [0.0, 0.02]       # s, applied in simulated time (lockstep)
  joint_pos_noise: 0.005             # rad std
  joint_vel_noise: 0.1               # rad/s std
  gyro_noise: 0.02                   # rad/s std
  gyro_bias: [[-0.02, 0.02], [-0.02, 0.02], [-0.02, 0.02]]
  accel_noise: 0.05
  link_mass_spread: [0.0, 0.05]      # each link's mass x uniform(1 - s, 1 + s)
  payload_mass: [0.0, 0.5]           # kg on the front trunk
  payload_offset: [[-0.05, 0.05], [-0.03, 0.03], [0.0, 0.05]]
  imu_tilt: [[-0.02, 0.02], [-0.02, 0.02]]   # rad roll, pitch
  joint_friction_scale: [0.5, 2.0]
  initial_joint_offset: 0.05         # rad: the stand-up starts from a slightly different pose each trial
