# "The robot" of the closed loop (issue 34, results/closed_loop.md): a PyBullet driver whose motors, latency and
# mass differ from nominal and from every training config (motor_strength 0.9-1.1 and mass 0.9-1.1 in training;
# no torque-speed line, joint friction or payload in the servo students' training). Its fixed values are what
# `identify` must find from recordings stripped of /sim/*; no training config names them. The sensor side is that
# of config/campaign/default.yaml (noise, gyro bias, IMU tilt, initial joint offset), drawn per trial.
driver:
  motor_strength: 0.92
  command_latency: 0.012            # s
  motor_no_load_speed: 38.0         # rad/s
  mass_scale: 1.05
  payload_mass: 1.2                 # kg on the front trunk
  joint_friction_scale: 1.8
  friction_scale: 0.9
  joint_pos_noise: 0.005
  joint_vel_noise: 0.1
  gyro_noise: 0.02
  gyro_bias: [[-0.02, 0.02], [-0.02, 0.02], [-0.02, 0.02]]
  accel_noise: 0.05
  imu_tilt: [[-0.02, 0.02], [-0.02, 0.02]]
  initial_joint_offset: 0.05
beyond_training: [motor_no_load_speed, payload_mass, joint_friction_scale]
