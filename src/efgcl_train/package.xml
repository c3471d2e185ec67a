<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>efgcl_train</name>
  <version>0.1.0</version>
  <description>EFGCL training: batched MuJoCo env, Jump/Backflip/Lateral-flip tasks, assist forces, adaptive curriculum, PPO.</description>
  <maintainer email="dev@efgcl.local">EFGCL developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>kleiyn_description</exec_depend>
  <exec_depend>efgcl_interface</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <!-- rsl-rl-lib, tensordict, tensorboard, onnx, onnxscript, mujoco-warp, ray: no rosdep keys; pip install -r requirements.txt -->
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
