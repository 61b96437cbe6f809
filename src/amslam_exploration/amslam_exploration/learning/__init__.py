"""Offline tools of the exploration policies (they use the simulator; nodes never import them).

    python -m amslam_exploration.learning dataset ...   # the exploration dataset
    python -m amslam_exploration.learning train ...     # the multimodal exploration transformer
    python -m amslam_exploration.learning eval ...      # offline metrics on held-out segments
    python -m amslam_exploration.learning prior ...     # the semantic search's location prior
"""
