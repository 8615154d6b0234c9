<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dimc_controller</name>
  <version>0.1.0</version>
  <description>Demonstration-Informed Image-Motion Controller of the robotic ultrasound stack
    (Find and Hold on the mask features, probe-frame twists for the safety supervisor), the
    60 s robot self-probe that measures the image response per axis, and the task-relevant view
    shared by DIMC, the console and the episode scorer.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>rus_interfaces</exec_depend>

  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
