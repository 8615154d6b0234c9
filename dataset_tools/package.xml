<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dataset_tools</name>
  <version>0.1.0</version>
  <description>Offline analysis of Sonologger sessions (paper Sec. III-B-D, Fig. 2, Table II): image
    latency, still-move-still segmentation, relative-rotation labels, chunks and splits, features,
    behavioural statistics and the exported DIMC parameters; IMU validation; scoring and figures.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>dimc_controller</exec_depend>
  <exec_depend>rus_bag</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>sonologger_driver</exec_depend>
  <exec_depend>us_perception</exec_depend>
  <exec_depend>python3-imufusion-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>geometry_msgs</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>rus_interfaces</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
