"""amslam_sim."""
