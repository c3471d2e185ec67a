<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_interface</name>
  <version>0.1.0</version>
  <description>The EFGCL policy contract shared by training, nodes and analysis: observation and action maps,
    artifact metadata with the success test, topic names, QoS as data, integer-nanosecond time.
    Plain Python, numpy and array-api-compat: importable without rclpy, MuJoCo or torch.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>python3-numpy</exec_depend>
  <!-- array-api-compat (pip: array-api-compat; no rosdep key): one array code path for numpy and torch -->
  <exec_depend>python3-torch</exec_depend>
  <!-- an .onnx student loads through onnxruntime -->
  <exec_depend>python3-onnxruntime-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
