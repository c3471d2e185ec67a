<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_bullet_driver</name>
  <version>0.1.0</version>
  <description>KLEIYN on PyBullet behind the driver topic contract, from the URDF alone: a second physics
    engine (contact model, integrator) for the students, with efgcl_driver_shell's node shell.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>kleiyn_description</exec_depend>
  <exec_depend>efgcl_interface</exec_depend>
  <exec_depend>efgcl_driver_shell</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- pip: pybullet (3.2.7, the cp311 wheel) -->
  <exec_depend>python3-pybullet-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
