<!-- The simulated robot: a simulated driver (MuJoCo bridge, or the PyBullet driver) + policy node + MCAP recorder.
     ros2 launch efgcl_bringup sim.launch.xml task:=backflip
     ros2 launch efgcl_bringup sim.launch.xml task:=jump driver:=bullet pd_rate:=500.0
     On a pip-only machine `ros2 run efgcl_tools demo` starts exactly these nodes, read from this file. -->
<launch>
  <arg name="task" default="jump" description="jump | backflip | lateral_flip"/>
  <arg name="policy" default="$(find-pkg-share efgcl_bringup)/policies/$(var task)_student.pt"/>
  <arg name="command" default="-1.0" description="task command; below 0: the middle of the student's trained range"/>
  <arg name="driver" default="mujoco"
       description="the simulated robot's physics: mujoco (efgcl_sim_bridge, the students' own model) or bullet (efgcl_bullet_driver, from the URDF)">
    <choice value="mujoco"/>
    <choice value="bullet"/>
  </arg>
  <arg name="pd_rate" default="1000.0" description="Hz of the simulated motor drivers' PD loop: a divisor of the 1000 Hz physics"/>
  <arg name="allow_slower_pd_loop" default="false"
       description="true: the policy node runs a student on a PD loop slower than the one it states (warned, not refused), to measure what it needs (campaign --measure-pd-rate, driver_requirements)"/>
  <arg name="gap_file" default="$(find-pkg-share efgcl_bringup)/config/nodes/driver.yaml"
       description="a driver parameter file with reality-gap values (e.g. config/nodes/driver_gap.yaml)"/>
  <arg name="lockstep" default="true" description="bridge and policy in lockstep (false: the wall clock)"/>
  <arg name="namespace" default="" description="the robot's namespace (several robots in one domain)"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="demo.mcap"/>
  <arg name="overwrite" default="false" description="true: the recorder replaces an existing bag"/>
  <arg name="auto_start" default="true"/>
  <arg name="estimator" default="false"
       description="the onboard state estimator node beside the policy (odom, contacts, flight, rotation, CoM), which then places the base in TF (odom -> base; the simulator's ground truth stays on sim/ground_truth). Off by default in the simulated graph: in lockstep, with the driver waiting for its estimate of each tick, it cost 4.5x in speed on a 2-core machine (Jump demo 3.5-3.7x -> 0.77-0.82x real time, 2026-12-20); the tools judge from the estimator run over the recording instead"/>
  <arg name="sensors_between_ticks" default="$(var estimator)"
       description="lockstep: the driver sends its sensors at every publish period (500 Hz), as a robot's driver does, not only at the ticks (an estimate's accuracy needs them)"/>
  <arg name="max_tilt_running" default="-1.0" description="rad; below 0: the student's task's limit (none for a flip, which turns the base over)"/>
  <arg name="sensor_timeout_periods" default="2.0"/>
  <arg name="sim_prefix" default="nice -n 5"
       description="launch prefix of bridge and policy: in lockstep they run flat out, and the recorder must keep up"/>
  <arg name="thread_priority" default="0"
       description="SCHED_FIFO priority of the policy node's threads (0: off): a paced run shares the wall clock with whatever else runs, as a robot's computer does"/>
  <arg name="bridge_prefix" default="$(var sim_prefix)"
       description="launch prefix of the bridge (with thread_priority: chrt -f 45, the driver stand-in real-time too)"/>

  <group>
    <push-ros-namespace namespace="$(var namespace)"/>
    <!-- named driver whichever engine (efgcl_interface.command.DEFAULT_DRIVER_NODE): as the tools and parameter files know it -->
    <node pkg="$(if $(equals $(var driver) bullet) efgcl_bullet_driver efgcl_sim_bridge)"
          exec="$(if $(equals $(var driver) bullet) bullet_driver sim_bridge)"
          name="driver" output="screen" launch-prefix="$(var bridge_prefix)">
      <param from="$(find-pkg-share efgcl_bringup)/config/nodes/driver.yaml"/>
      <param from="$(var gap_file)"/>
      <param name="pd_rate_hz" value="$(var pd_rate)"/>
      <param name="lockstep" value="$(var lockstep)"/>
      <param name="wait_for_recorder" value="$(var record)"/>
      <param name="sensors_between_ticks" value="$(var sensors_between_ticks)"/>
      <!-- one parent for the base frame: the estimator's odom -> base where it runs, else world -> base -->
      <param name="publish_base_tf" value="$(if $(var estimator) false true)"/>
      <!-- lockstep: the estimator in the lock (outside it, it fell seconds of driver time behind) -->
      <param name="wait_for_estimator" value="$(var estimator)"/>
      <remap from="/clock" to="clock"/>
      <remap from="/diagnostics" to="diagnostics"/>
      <remap from="/tf" to="tf"/>
      <remap from="/tf_static" to="tf_static"/>
    </node>
    <node pkg="efgcl_policy_node" exec="policy_node" name="policy_node" output="screen" launch-prefix="$(var sim_prefix)">
      <param from="$(find-pkg-share efgcl_bringup)/config/nodes/policy_node.yaml"/>
      <param name="policy" value="$(var policy)"/>
      <param name="command" value="$(var command)"/>
      <param name="auto_start" value="$(var auto_start)"/>
      <param name="max_tilt_running" value="$(var max_tilt_running)"/>
      <param name="sensor_timeout_periods" value="$(var sensor_timeout_periods)"/>
      <param name="allow_slower_pd_loop" value="$(var allow_slower_pd_loop)"/>
      <param name="thread_priority" value="$(var thread_priority)"/>
      <param name="tick_on_sensors" value="$(var lockstep)"/>
      <param name="sensor_reliable" value="$(var lockstep)"/>
      <param name="sensor_watchdog_timeout" value="5.0"/>
      <!-- lockstep: every sensor message is a callback; the EventsExecutor's is the cheaper one (issue 36) -->
      <param name="executor" value="$(if $(var lockstep) events single)"/>
      <remap from="/clock" to="clock"/>
      <remap from="/diagnostics" to="diagnostics"/>
    </node>
    <node pkg="efgcl_estimator" exec="state_estimator" name="state_estimator" output="screen" if="$(var estimator)"
          launch-prefix="$(var sim_prefix)">
      <param name="sensor_reliable" value="$(var lockstep)"/>
      <!-- its estimates held until the recorder's readers are matched: the recording starts with the first -->
      <param name="wait_for_recorder" value="$(var record)"/>
      <remap from="/diagnostics" to="diagnostics"/>
      <remap from="/tf" to="tf"/>
    </node>
    <node pkg="efgcl_recording" exec="mcap_recorder" name="mcap_recorder" output="screen" if="$(var record)">
      <param name="output" value="$(var bag)"/>
      <param name="overwrite" value="$(var overwrite)"/>
      <remap from="/clock" to="clock"/>
      <remap from="/diagnostics" to="diagnostics"/>
      <remap from="/tf" to="tf"/>
      <remap from="/tf_static" to="tf_static"/>
    </node>
  </group>
</launch>
