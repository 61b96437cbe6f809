"""amslam_ros2cli."""
