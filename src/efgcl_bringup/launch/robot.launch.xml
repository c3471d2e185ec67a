<!-- The real robot: policy node + MCAP recorder against a driver that honours docs/driver_contract.md.
     Bring the driver up first and run `ros2 run efgcl_tools driver_conformance -driver-node NAME`.
     ros2 launch efgcl_bringup robot.launch.xml driver_node:=kleiyn_driver task:=jump command:=0.2 -->
<launch>
  <arg name="task" default="jump"/>
  <arg name="policy" default="$(find-pkg-share efgcl_bringup)/policies/$(var task)_student.pt"/>
  <arg name="command" default="-1.0" description="below 0: the middle of the student's trained range"/>
  <arg name="driver_node" default="kleiyn_driver" description="the driver node whose kp/kd are verified"/>
  <arg name="namespace" default=""/>
  <arg name="record" default="true"/>
  <arg name="bag" default="robot.mcap"/>
  <arg name="overwrite" default="false" description="true: the recorder replaces an existing bag"/>
  <arg name="max_tilt_running" default="-1.0" description="rad; below 0: the student's task's limit (none for a flip)"/>
  <arg name="require_operator" default="true"
       description="the deadman: no motion without an operator heartbeat (a gamepad with joy_mapping.yaml, or operator/heartbeat)"/>
  <arg name="thread_priority" default="50" description="SCHED_FIFO priority of the policy's control thread (0: off)"/>
  <arg name="lock_memory" default="true" description="mlockall in the policy node"/>
  <arg name="use_ros_state_publisher" default="false"
       description="true: ROS's robot_state_publisher (a Jazzy install); false: efgcl_policy_node's state_publisher (pip-only)"/>

  <group>
    <push-ros-namespace namespace="$(var namespace)"/>
    <node pkg="efgcl_policy_node" exec="policy_node" name="policy_node" output="screen">
      <param from="$(find-pkg-share efgcl_bringup)/config/nodes/policy_node.yaml"/>
      <param from="$(find-pkg-share efgcl_bringup)/config/nodes/joy_mapping.yaml"/>
      <param name="require_operator" value="$(var require_operator)"/>
      <param name="thread_priority" value="$(var thread_priority)"/>
      <param name="lock_memory" value="$(var lock_memory)"/>
      <param name="gc_policy" value="outside_motions"/>
      <param name="policy" value="$(var policy)"/>
      <param name="command" value="$(var command)"/>
      <param name="driver_node" value="$(var driver_node)"/>
      <param name="max_tilt_running" value="$(var max_tilt_running)"/>
      <param name="auto_start" value="false"/>
    </node>
    <!-- the robot's TF tree from joint_states and the URDF, so Foxglove / RViz and the recordings show it -->
    <node pkg="robot_state_publisher" exec="robot_state_publisher" name="robot_state_publisher" output="screen"
          if="$(var use_ros_state_publisher)">
      <param name="robot_description" value="$(file-content $(find-pkg-share kleiyn_description)/urdf/kleiyn.urdf)" type="str"/>
    </node>
    <node pkg="efgcl_policy_node" exec="state_publisher" name="state_publisher" output="screen"
          unless="$(var use_ros_state_publisher)"/>
    <!-- the onboard estimate (odom, odom -> base TF, contacts, flight, rotation, CoM) from encoders and IMU -->
    <node pkg="efgcl_estimator" exec="state_estimator" name="state_estimator" output="screen">
      <!-- its estimates held until the recorder's readers are matched: the recording starts with the first -->
      <param name="wait_for_recorder" value="$(var record)"/>
    </node>
    <node pkg="efgcl_recording" exec="mcap_recorder" name="mcap_recorder" output="screen" if="$(var record)">
      <param name="output" value="$(var bag)"/>
      <param name="overwrite" value="$(var overwrite)"/>
    </node>
  </group>
</launch>
