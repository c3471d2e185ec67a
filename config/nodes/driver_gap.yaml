# The bridge standing in for the real robot: the reality gap on (within the student's training ranges).
/**/driver:
  ros__parameters:
    mass_scale: 1.05
    friction_scale: 0.8
    motor_strength: 0.95
    command_latency: 0.01
    joint_pos_noise: 0.005
    joint_vel_noise: 0.1
    gyro_noise: 0.02
    gyro_bias: [0.01, -0.01, 0.0]
    accel_noise: 0.05
    seed: 1
