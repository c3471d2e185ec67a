# ros2 run efgcl_policy_node policy_node --ros-args --params-file config/nodes/policy_node.yaml
/**/policy_node:
  ros__parameters:
    policy: policies/jump_student.pt
    command: 0.25              # target height (m) for Jump
    auto_start: false          # true: start the motion ready_duration s after standing up
    stand_up_duration: 2.0     # s, interpolation to the default pose
    ready_duration: 1.0
    sensor_timeout_periods: 2.0
    max_tilt: 0.8              # rad outside RUNNING
    max_tilt_running: -1.0     # rad during RUNNING; < 0: the student's task's limit (1.2 jump, none for flips); 0 off
    max_tilt_hold: -1.0        # rad in HOLD after the motion (< 0: the task's, 1.2): a landing stumble recovers
    driver_node: sim_bridge    # whose kp/kd parameters are verified
    allow_unverified_gains: false
