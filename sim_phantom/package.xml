<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_phantom</name>
  <version>0.1.0</version>
  <description>The simulated hardware of the robotic ultrasound stack: a MuJoCo FR5 with a probe on a
    six-axis F/T sensor, the force bench and the dynamic bladder phantom with their syringes, an FR5
    controller emulator speaking the real TCP protocol, and the experiment drivers.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>fr5_emulator</exec_depend>
  <exec_depend>ft_driver</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>rus_interfaces</exec_depend>
  <exec_depend>sonologger_driver</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>fr5_bridge</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
