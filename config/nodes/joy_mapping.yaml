# A gamepad for the policy node (sensor_msgs/Joy from ROS's joy_node on the topic `joy`): indices as an
# Xbox-style pad reports them under joy_node (buttons A=0, B=1, X=2, Y=3, LB=4, RB=5, BACK=6, START=7; axis 1 =
# left stick vertical). -1 leaves a function unmapped. robot.launch.xml loads this file.
/**/policy_node:
  ros__parameters:
    joy_damp_button: 1       # B: emergency stop, latched damping from any state
    joy_reset_button: 6      # BACK: reset to PASSIVE (the only way out of ESTOP)
    joy_start_button: 7      # START: READY -> RUNNING
    joy_deadman_button: 4    # LB: a Joy message is an operator heartbeat only while LB is held
    joy_command_axis: 1      # left stick: the task command over the student's trained range, outside RUNNING
