<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rus_common</name>
  <version>0.1.0</version>
  <description>Shared node plumbing of the robotic ultrasound stack: QoS profiles by data class,
    dataclass-backed parameter schemas, the Jazzy node main, and the executor that runs
    independent jobs on a local process pool or a Dask cluster.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- rus_common.serial_link: the serial drivers' pyserial port (imported lazily) -->
  <exec_depend>python3-serial</exec_depend>
  <!-- rus_common.executor, only for a cluster address (imported lazily) -->
  <exec_depend>python3-distributed-pip</exec_depend>

  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
