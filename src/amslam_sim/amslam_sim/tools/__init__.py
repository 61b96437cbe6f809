"""Command-line entry points (``python -m amslam_sim.tools.<name>``)."""
