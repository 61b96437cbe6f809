cmake_minimum_required(VERSION 3.8)
project(amslam_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# Every interface file of the package; CONFIGURE_DEPENDS re-runs the configure when one is added.
file(GLOB _interfaces RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
  msg/*.msg srv/*.srv)
list(SORT _interfaces)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${_interfaces}
  DEPENDENCIES builtin_interfaces std_msgs sensor_msgs nav_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
