<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>us_perception</name>
  <version>0.1.0</version>
  <description>Ultrasound perception (paper Sec. III-D): polar to sector scan conversion, a raw-image
    coupling gate, lumen segmentation (U-Net on ONNX Runtime, torch or a classical baseline behind
    one interface), a plausibility gate and the mask features DIMC consumes; plus the F* search.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>rus_interfaces</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-onnxruntime-pip</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-torch</exec_depend>

  <test_depend>sim_phantom</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
