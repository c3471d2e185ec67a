# ros2 run efgcl_policy_node policy_node --ros-args --params-file config/nodes/policy_node.yaml
# Every parameter at its default; the launch files set policy, command and the mode on top of it.
# generated from efgcl_interface.node_params by scripts/generate_params.py: edit the schema, not this file
/**/policy_node:
  ros__parameters:
    policy: policies/jump_student.pt # the exported student (.pt with its metadata)
    command: -1.0                    # the task command, in the student's command unit (below 0: the middle of the trained range); settable outside RUNNING
    stand_up_duration: 2.0           # interpolation to the default pose (s)
    ready_duration: 1.0              # in READY before auto_start fires (s)
    auto_start: false                # start the motion ready_duration s after standing up
    sensor_timeout_periods: 2.0      # sensors are stale after this many control periods
    start_at: -1.0                   # >= 0: start RUNNING at the first tick at or after this time (replays) (s)
    max_tilt: 0.8                    # base tilt that faults outside RUNNING and HOLD (rad)
    max_tilt_running: -1.0           # tilt that faults in RUNNING (< 0: the student's task's limit, none for a flip; 0: off) (rad)
    max_tilt_hold: -1.0              # tilt that faults in HOLD (a landing stumble below it is held; < 0: the task's) (rad)
    require_operator: false          # the deadman: no stand-up or motion without an operator heartbeat
    operator_timeout: 0.5            # wall time after the last heartbeat before ESTOP (s)
    joy_start_button: -1             # Joy index of the start (READY -> RUNNING) (-1: none)
    joy_reset_button: -1             # Joy index of the reset (back to PASSIVE, leaves ESTOP) (-1: none)
    joy_damp_button: -1              # Joy index of the emergency stop (latched damping) (-1: none)
    joy_deadman_button: -1           # Joy index of the deadman: a Joy message is a heartbeat only while it is held (-1: any message) (-1: none)
    joy_command_axis: -1             # Joy index of the axis setting the command over the trained range outside RUNNING (-1: none)
    thread_priority: 0               # SCHED_FIFO priority of the control thread (0: off)
    cpu_affinity: [-1]               # CPUs this process may run on ([-1]: all)
    lock_memory: false               # mlockall: no page faults in the control loop
    gc_policy: default               # default | outside_motions (frozen after warm-up, off while RUNNING)
    driver_node: driver              # the driver node whose kp/kd/joint_names are verified
    allow_unverified_gains: false    # skip the PD gain check (warns)
    allow_slower_pd_loop: false      # a campaign measuring the PD rate a student needs (driver_requirements): a driver's PD loop slower than the student's is said, not refused; the gains are still checked. Never on a robot
    executor: single                 # rclpy executor: single (SingleThreadedExecutor) or events (EventsExecutor; sim.launch.xml's lockstep graph, where the sensors drive the ticks)
    tick_on_sensors: false           # tick on the driver's sensor stamps instead of a timer
    sensor_watchdog_timeout: 0.0     # tick_on_sensors: wall time without a control tick before FAULT (<= 0: sensor_timeout_periods control periods) (s)
    sensor_reliable: false           # subscribe the sensors reliably (a lockstep driver publishes so)
