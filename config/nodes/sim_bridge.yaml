# ros2 run efgcl_sim_bridge sim_bridge --ros-args --params-file config/nodes/sim_bridge.yaml
# The nominal robot: every reality-gap parameter off. kp/kd default to kleiyn_description's gains.
# sim.launch.xml also starts efgcl_bullet_driver with it (driver:=bullet; the node is named sim_bridge there).
/**/sim_bridge:
  ros__parameters:
    physics_rate: 1000.0       # Hz of the physics; the PD loop runs at pd_rate_hz (default: this rate)
    publish_rate: 500.0        # Hz, /joint_states and /imu/data
    real_time_factor: 1.0      # <= 0: as fast as possible (with /clock)
    command_timeout: 0.1       # s without a valid command -> damping
    damping_kd: 1.0            # Nm s/rad in damping mode
    mass_scale: 1.0
    friction_scale: 1.0
    motor_strength: 1.0
    command_latency: 0.0       # s
    joint_pos_noise: 0.0       # rad std
    joint_vel_noise: 0.0       # rad/s std
    gyro_noise: 0.0            # rad/s std
    gyro_bias: [0.0, 0.0, 0.0]
    accel_noise: 0.0
    seed: 0
