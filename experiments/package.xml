<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>experiments</name>
  <version>0.1.0</version>
  <description>Experiment drivers that start the live simulated stack, run the paper's protocols and
    write results/: the force-bench experiments (Table I, syringe, safety) and their console.</description>
  <maintainer email="maintainers@rus-stack.invalid">RUS stack maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>dataset_tools</exec_depend>
  <exec_depend>dimc_controller</exec_depend>
  <exec_depend>force_admittance</exec_depend>
  <exec_depend>fr5_bridge</exec_depend>
  <exec_depend>ft_driver</exec_depend>
  <exec_depend>fr5_emulator</exec_depend>
  <exec_depend>rus_bag</exec_depend>
  <exec_depend>rus_common</exec_depend>
  <exec_depend>rus_interfaces</exec_depend>
  <exec_depend>safety_supervisor</exec_depend>
  <exec_depend>sim_phantom</exec_depend>
  <exec_depend>us_perception</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-distributed-pip</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
