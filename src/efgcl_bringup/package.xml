<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_bringup</name>
  <version>0.1.0</version>
  <description>Launch files for the simulated robot (bridge + policy + recorder) and the real robot (policy + recorder
    against a driver), installed with the node parameter files, campaign gap files and the shipped students.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>efgcl_sim_bridge</exec_depend>
  <exec_depend>efgcl_bullet_driver</exec_depend>
  <exec_depend>efgcl_policy_node</exec_depend>
  <exec_depend>efgcl_recording</exec_depend>
  <exec_depend>efgcl_estimator</exec_depend>
  <exec_depend>launch_xml</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>kleiyn_description</exec_depend>
  <!-- robot.launch.xml use_ros_state_publisher:=true starts ROS's; the default is efgcl_policy_node's state_publisher -->
  <exec_depend>robot_state_publisher</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
