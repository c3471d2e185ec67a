<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_recording</name>
  <version>0.1.0</version>
  <description>The robot side's MCAP stack: the recorder (rosbag2's folder, metadata and QoS rules), replay and repair, and the MCAP reading helpers the tools share (no simulator, no plotting, no policy).</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>efgcl_interface</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
