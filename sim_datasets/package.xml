<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_datasets</name>
  <version>0.1.0</version>
  <description>Offline simulated data: freehand Sonologger demonstration corpora with their ground
    truth, the teleoperated IMU recording of Table II, and the perception training and held-out
    evaluation sets (with the U-Net training and evaluation commands).</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>dataset_tools</exec_depend>
  <exec_depend>fr5_emulator</exec_depend>
  <exec_depend>rus_bag</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>sim_phantom</exec_depend>
  <exec_depend>sonologger_driver</exec_depend>
  <exec_depend>us_perception</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-onnx-pip</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
