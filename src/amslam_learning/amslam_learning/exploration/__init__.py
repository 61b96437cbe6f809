"""The exploration tools that run the simulator (the learners in
:mod:`amslam_exploration.learning` only read what these write).

    python -m amslam_learning.exploration dataset ...   # the exploration dataset
    python -m amslam_learning.exploration eval ...      # offline metrics on held-out segments
    python -m amslam_learning.exploration areas ...     # the close-sighting mask areas
    python -m amslam_learning.exploration prior ...     # the semantic search's location prior
"""
