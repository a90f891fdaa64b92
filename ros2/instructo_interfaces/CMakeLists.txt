# instructo's interfaces, built with the pip-installed ament and rosidl tools (the ROS 2 Kilted
# wheels) into the project's venv: `make ros2` runs cmake with the venv as prefix.
cmake_minimum_required(VERSION 3.16)
project(instructo_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)

# Wheel bug: the message wheels export `*__rosidl_generator_py` targets whose include paths point
# into the container the wheels were built in (/opt/python/cp311-cp311/...). Point them at this
# Python's headers and NumPy's instead.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
get_property(_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _imported)
  if(_target MATCHES "__rosidl_generator_py$")
    set_target_properties(${_target} PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ObjectState.msg"
  "msg/ObjectStates.msg"
  "msg/ObjectSpec.msg"
  "msg/ObjectTarget.msg"
  "msg/Vacuum.msg"
  "action/MoveTip.action"
  "action/Suction.action"
  "action/Locate.action"
  "srv/Describe.srv"
  "srv/Snapshot.srv"
  "srv/Restore.srv"
  DEPENDENCIES builtin_interfaces geometry_msgs std_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
