"""amslam_planning."""
