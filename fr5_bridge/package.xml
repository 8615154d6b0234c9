<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fr5_bridge</name>
  <version>0.1.0</version>
  <description>The one robot interface of the robotic ultrasound stack: a standard-library client of the
    Fairino FR5 controller protocol (XML-RPC on 20003, real-time state on 20004) that executes only
    safety/cmd_twist as tool-frame ServoCart increments, with its own watchdog.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>rus_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>fr5_emulator</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
