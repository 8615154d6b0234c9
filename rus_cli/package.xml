<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rus_cli</name>
  <version>0.1.0</version>
  <description>rus2: the everyday subset of the ros2 command line (node list; topic
    list/info/echo/hz; param list/get/set/dump/describe; service list/call) for a graph whose
    ROS 2 comes from the PyPI wheels, which bring no ros2cli. It never shadows ros2 and hands
    its command line to a real ros2 where one is installed.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>force_admittance</test_depend>
  <test_depend>safety_supervisor</test_depend>
  <test_depend>rus_interfaces</test_depend>
  <test_depend>std_srvs</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
