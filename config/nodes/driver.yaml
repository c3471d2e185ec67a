# ros2 run efgcl_sim_bridge sim_bridge --ros-args --params-file config/nodes/driver.yaml
# The nominal robot: every reality-gap parameter off. kp/kd default to kleiyn_description's gains.
# Either engine runs as the node 'driver' (sim.launch.xml driver:=mujoco|bullet).
# generated from efgcl_interface.node_params by scripts/generate_params.py: edit the schema, not this file
/**/driver:
  ros__parameters:
    physics_rate: 1000.0             # physics and the motor drivers' PD loop (Hz)
    publish_rate: 500.0              # joint_states/imu (paced) and the ground truth (Hz)
    real_time_factor: 1.0            # paced mode: simulated s per wall s (<= 0: as fast as it goes)
    lockstep: false                  # step one control period per policy command (see the node doc)
    control_rate: 50.0               # the policy's ticks (lockstep) (Hz)
    sensors_between_ticks: false     # lockstep: publish joint_states and imu/data at every publish period, not only at the ticks (an estimator's rate, as a robot's driver sends them; the ticks' samples stay the same)
    ground_truth_rate: 100.0         # lockstep: sim/ground_truth and sim/com (paced: publish_rate) (Hz)
    tf_rate: 50.0                    # TF of the true state at most this often, on the driver's clock (a viewer's rate; sim/ground_truth keeps its own) (Hz)
    lockstep_deadline: 1.0           # lockstep: wall time to wait for a tick's command before a counted miss (s)
    command_timeout: 0.1             # driver time without a valid command before damping (s)
    damping_kd: 1.0                  # damping of the damping mode (Nm s/rad)
    commander_node: policy_node      # the one node whose joint_commands drive the motors (relative: in this node's namespace; the rest is refused and counted; empty: any publisher, for bring-up only)
    mass_scale: 1.0                  # reality gap: scale of every link's mass and inertia, in [0.05, 10] (changes apply at the next sim/reset)
    friction_scale: 1.0              # reality gap: scale of the sliding friction, in [0, 10] (changes apply at the next sim/reset)
    motor_strength: 1.0              # reality gap: scale of the torque limits, in [0, 10] (changes apply at the next sim/reset)
    command_latency: 0.0             # reality gap: from a command's arrival to the motors, in [0, 1] (changes apply at the next sim/reset) (s)
    joint_pos_noise: 0.0             # reality gap: std of joint position noise, in [0, 1] (changes apply at the next sim/reset) (rad)
    joint_vel_noise: 0.0             # reality gap: std of joint velocity noise, in [0, 10] (changes apply at the next sim/reset) (rad/s)
    gyro_noise: 0.0                  # reality gap: std of gyro noise, in [0, 10] (changes apply at the next sim/reset) (rad/s)
    gyro_bias: [0.0, 0.0, 0.0]       # reality gap: gyro bias (x, y, z), in [-10, 10] (changes apply at the next sim/reset) (rad/s)
    accel_noise: 0.0                 # reality gap: std of accelerometer noise, in [0, 50] (changes apply at the next sim/reset) (m/s^2)
    link_mass_spread: 0.0            # reality gap: each link's mass x uniform(1 -+ s), in [0, 0.95] (changes apply at the next sim/reset)
    payload_mass: 0.0                # reality gap: fixed to the front trunk, in [0, 50] (changes apply at the next sim/reset) (kg)
    payload_offset: [0.0, 0.0, 0.0]  # reality gap: the payload's position in the base frame, in [-1, 1] (changes apply at the next sim/reset) (m)
    imu_tilt: [0.0, 0.0]             # reality gap: (roll, pitch) IMU mounting error, in [-1.5, 1.5] (changes apply at the next sim/reset) (rad)
    joint_friction_scale: 1.0        # reality gap: scale of the joints' Coulomb friction, in [0, 100] (changes apply at the next sim/reset)
    initial_joint_offset: 0.0        # reality gap: each reset starts the joints uniform(-+) off the keyframe, in [0, 1] (changes apply at the next sim/reset) (rad)
    rotor_inertia_scale: 1.0         # reality gap: scale of the motors' reflected rotor inertia (MJCF armature), in [0, 10] (changes apply at the next sim/reset)
    motor_no_load_speed: 0.0         # reality gap: joint speed at which a motor's driving torque falls to 0, linearly from its limit at rest (0: no such limit), in [0, 1000] (changes apply at the next sim/reset) (rad/s)
    wait_for_recorder: false         # lockstep: start (and start again after sim/reset) only once the node recorder_node reads every topic of a run
    recorder_node: mcap_recorder     # the recorder that wait_for_recorder waits for (up to 10 s after it is named); empty: the first tick is held until one is named
    wait_for_estimator: false        # lockstep: step a tick only once odom is stamped with the tick's sensors (the estimator has taken every sample up to them)
    estimate_lag_ticks: 1            # lockstep with wait_for_estimator: the estimate may trail the tick by this many control periods (0: it must reach the tick's sensors; more lets the estimator work on one tick while the driver steps the next) (ticks)
    publish_clock: true              # publish simulated time on /clock
    publish_base_tf: true            # publish TF world -> base from ground truth (false where a state estimator publishes odom -> base)
    imu_frame: imu_link              # frame_id of imu/data
    seed: 0                          # seed of the sensor noise and the drawn gap terms (at the next sim/reset)
