<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fr5_emulator</name>
  <version>0.1.0</version>
  <description>A software-in-the-loop Fairino FR5 controller: the XML-RPC service on 20003 and the
    20004 real-time state push of the real controller, with servo interpolation and the FR5
    kinematics, driving a kinematic arm or the MuJoCo world. Depends on no ROS package.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
