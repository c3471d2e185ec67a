<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <!-- Built by scripts/setup.sh only where no tf2_msgs exists (a pip-only machine): the same message
       definition as ROS's tf2_msgs (ros2/geometry2), so /tf on the wire is what RViz and Foxglove read.
       A Jazzy install has the real package, and setup.sh uses it. -->
  <name>tf2_msgs</name>
  <version>0.36.0</version>
  <description>tf2_msgs/msg/TFMessage for machines without a ROS 2 install (the interface only)</description>
  <maintainer email="maintainers@efgcl.dev">EFGCL maintainers</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
