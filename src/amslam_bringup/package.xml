<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>amslam_bringup</name>
  <version>0.1.0</version>
  <description>The orchestrator: starts the node graph as processes, waits for readiness, drives episodes and evaluations.</description>
  <maintainer email="amslam-dev@users.noreply.github.com">amslam developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>amslam_common</exec_depend>
  <exec_depend>amslam_msgs</exec_depend>
  <exec_depend>amslam_sim</exec_depend>
  <exec_depend>amslam_mapping</exec_depend>
  <exec_depend>amslam_ros2cli</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <!-- pip only (no rosdep keys): foxglove-sdk, mcap, mcap-ros2-support (requirements.txt) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
