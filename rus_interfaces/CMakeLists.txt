cmake_minimum_required(VERSION 3.16)
project(rus_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

# Workaround for ROS 2 from PyPI wheels only (RUS_PYPI_WHEELS=ON, set by scripts/setup):
# the wheels' exported rosidl_generator_py targets carry the include paths of the machine that
# built them. Point them at this machine's Python and NumPy headers. A normal colcon build on a
# real Jazzy install never sets the option, so it is unaffected.
option(RUS_PYPI_WHEELS "Building against ROS 2 Jazzy PyPI wheels" OFF)
if(RUS_PYPI_WHEELS)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
  foreach(_dep std_msgs builtin_interfaces)
    set(_target "${_dep}::${_dep}__rosidl_generator_py")
    if(TARGET ${_target})
      set_target_properties(${_target} PROPERTIES
        INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
    endif()
  endforeach()
endif()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ImageFeatures.msg"
  "msg/DimcState.msg"
  "msg/SafetyState.msg"
  "msg/ForceState.msg"
  "msg/RobotStatus.msg"
  "msg/SimTruth.msg"
  "msg/SyringeCommand.msg"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
