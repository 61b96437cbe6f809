"""amslam_mapping."""
