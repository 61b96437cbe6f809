"""amslam_bringup."""
