# draws.yaml for the PyBullet driver, which has no rotor inertia term (its joints have no armature).
# Identification draws (issue 33): the robot differs by actuator, latency and mass terms drawn beyond the
# students' training randomisation (motor_strength 0.9-1.1 and mass 0.9-1.1 in training; rotor inertia, joint
# friction and a torque-speed line not randomised at all), plus the sensor side of config/campaign/default.yaml.
# `identify` must recover the first block from a recording of each draw stripped of /sim/*.
driver:
  motor_strength: [0.75, 1.25]
  command_latency: [0.0, 0.03]       # s
  joint_friction_scale: [0.5, 3.0]
  motor_no_load_speed: [30.0, 60.0]  # rad/s
  mass_scale: [0.85, 1.15]
  payload_mass: [0.0, 1.5]           # kg on the front trunk
  # nuisance terms identify does not fit
  friction_scale: [0.65, 1.3]
  joint_pos_noise: 0.005
  joint_vel_noise: 0.1
  gyro_noise: 0.02
  gyro_bias: [[-0.02, 0.02], [-0.02, 0.02], [-0.02, 0.02]]
  accel_noise: 0.05
  imu_tilt: [[-0.02, 0.02], [-0.02, 0.02]]
  initial_joint_offset: 0.05
