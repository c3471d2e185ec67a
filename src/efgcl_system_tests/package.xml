<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_system_tests</name>
  <version>0.1.0</version>
  <description>The workspace's system tests, no product code (as ROS 2's system_tests are): the tests that span
    packages (the nodes as separate processes over DDS, the launch files and recordings held to the real tools'
    rules, training to a student and the student through the nodes, the command-line tools' refusals), so that
    `colcon test` runs them with each package's own.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <test_depend>python3-pytest</test_depend>
  <test_depend>efgcl_testing</test_depend>
  <test_depend>efgcl_interface</test_depend>
  <test_depend>kleiyn_description</test_depend>
  <test_depend>efgcl_train</test_depend>
  <test_depend>efgcl_policy_node</test_depend>
  <test_depend>efgcl_recording</test_depend>
  <test_depend>efgcl_driver_shell</test_depend>
  <test_depend>efgcl_sim_bridge</test_depend>
  <test_depend>efgcl_bullet_driver</test_depend>
  <test_depend>efgcl_estimator</test_depend>
  <test_depend>efgcl_tools</test_depend>
  <test_depend>efgcl_bringup</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
