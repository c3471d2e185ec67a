<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_testing</name>
  <version>0.1.0</version>
  <description>Test support, not product code: the multi-process ROS 2 harness the workspace's tests and
    benchmarks use (executables resolved as ros2 run does, started as separate processes, a test-side rclpy node
    with timed waits on conditions, one ROS domain per test). A package that tests with it names it as a
    test_depend.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
