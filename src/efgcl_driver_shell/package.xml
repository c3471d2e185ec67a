<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_driver_shell</name>
  <version>0.1.0</version>
  <description>The engine-agnostic simulated KLEIYN driver behind the driver topic contract: the motor driver's
    PD at its rate, latency, sensor gaps (engine.py) and the ROS 2 node shell with its lockstep protocol
    (driver_node.py). The MuJoCo bridge and the PyBullet driver are engines on it.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>kleiyn_description</exec_depend>
  <exec_depend>efgcl_interface</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <!-- /tf and /tf_static; on a pip-only machine scripts/setup.sh builds its interface (interfaces/tf2_msgs) -->
  <exec_depend>tf2_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
