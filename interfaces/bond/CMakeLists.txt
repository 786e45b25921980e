# The bond definitions igwo_planner uses (see README.md): built by the Makefile with the
# ros-jazzy-* PyPI wheels only; an apt Jazzy install uses ros-jazzy-bond instead.
cmake_minimum_required(VERSION 3.16)
project(bond)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  msg/Constants.msg
  msg/Status.msg
  DEPENDENCIES builtin_interfaces std_msgs
)

# The wheels' exported include directories name their build machine: see that file.
include(${CMAKE_CURRENT_LIST_DIR}/../wheel_include_dirs.cmake)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
