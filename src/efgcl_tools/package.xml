<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_tools</name>
  <version>0.1.0</version>
  <description>Workstation tools: the ROS 2 demo and transfer campaign (the graph of sim.launch.xml), analysis and comparison of recordings, and the driver conformance check.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>efgcl_interface</exec_depend>
  <exec_depend>kleiyn_description</exec_depend>
  <exec_depend>efgcl_policy_node</exec_depend>
  <exec_depend>efgcl_recording</exec_depend>
  <exec_depend>efgcl_driver_shell</exec_depend>
  <exec_depend>efgcl_sim_bridge</exec_depend>
  <exec_depend>efgcl_bullet_driver</exec_depend>
  <exec_depend>efgcl_bringup</exec_depend>
  <exec_depend>efgcl_train</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
