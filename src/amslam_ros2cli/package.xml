<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amslam_ros2cli</name>
  <version>0.1.0</version>
  <description>A ros2 command (run, topic, node, service, param, bag, interface) on the rclpy graph API, for installs without ros2cli; rosbag2 bags in MCAP storage.</description>
  <maintainer email="amslam-dev@users.noreply.github.com">amslam developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>amslam_common</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <!-- pip only (no rosdep keys): mcap, mcap-ros2-support (requirements.txt) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
