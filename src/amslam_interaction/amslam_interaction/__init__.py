"""amslam_interaction."""
