<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>operator_console</name>
  <version>0.1.0</version>
  <description>The operator console of the robotic ultrasound stack: the sector image with the
    mask, the features against the task-relevant-view thresholds, DIMC's mode, |F| against F* and
    the supervisor's limits, the robot's status and probe pose, in rerun (native viewer, web viewer,
    .rrd) and on a Foxglove WebSocket server with the ROS 2 schemas; read-only unless the
    operator's actions are enabled; any bag written as an .rrd offline.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <!-- the message types it shows, resolved by name (operator_console/topics.py) -->
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rus_interfaces</exec_depend>
  <exec_depend>dimc_controller</exec_depend>
  <exec_depend>rus_bag</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rerun-sdk-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
