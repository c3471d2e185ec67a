<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>kleiyn_description</name>
  <version>0.1.0</version>
  <description>KLEIYN quadruped robot description: MJCF, URDF and a Python API of its joints, limits and gains.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
