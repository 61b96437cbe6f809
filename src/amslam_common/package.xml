<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amslam_common</name>
  <version>0.1.0</version>
  <description>Shared ROS glue of the amslam nodes: the loopback-only Fast DDS profile, numpy/Image conversions and blocking service calls.</description>
  <maintainer email="amslam-dev@users.noreply.github.com">amslam developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
