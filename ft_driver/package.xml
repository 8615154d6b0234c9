<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ft_driver</name>
  <version>0.1.0</version>
  <description>The PaXini PX6D six-axis force/torque sensor over USB CDC-ACM serial (921600 baud,
    6 x float32 at 1 kHz, CRC-8 frames): a pure codec with a resynchronising parser, transports
    from a registry (pyserial, a pty emulator with fault injection and unplug/replug), a documented
    axis-order/sign parameter, sensor and host tare, and ft/wrench (probe frame) at the sensor's
    rate with reconnect and status.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>fr5_bridge</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
