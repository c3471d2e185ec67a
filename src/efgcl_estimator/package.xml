<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_estimator</name>
  <version>0.1.0</version>
  <description>The robot side's state estimator: a linear Kalman filter of the base height and velocity from
    the IMU and leg kinematics (URDF), foot contacts, the flight phase, the unwrapped rotation about each base
    axis and the whole-body centre of mass, from joint_states and imu/data alone; the verdict of a motion from
    the estimate. No MuJoCo.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>kleiyn_description</exec_depend>
  <exec_depend>efgcl_interface</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- estimate (offline): the MCAP stack's schemas and rosbag2 records -->
  <exec_depend>efgcl_recording</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>efgcl_testing</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
