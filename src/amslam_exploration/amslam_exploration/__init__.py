"""amslam_exploration."""
