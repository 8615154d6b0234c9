<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sonologger_driver</name>
  <version>0.1.0</version>
  <description>Sonologger acquisition: the probe-clamped 6-axis IMU board over a documented serial
    protocol (sync, sequence, device time, raw accelerometer and gyroscope, CRC-16; 200 Hz) with
    magnetometer-free fusion (imufusion), and ultrasound frames from one of several sources, both
    stamped on one host clock. Publishes sonologger/imu and us/image_raw. Ships a board emulator on
    a pty with fault injection.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>python3-imufusion-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>

  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
