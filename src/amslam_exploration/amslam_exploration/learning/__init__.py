"""The exploration policy's learners: they read the rendered exploration dataset and import no
simulator (nodes never import them either).

    python -m amslam_exploration.learning train ...     # the multimodal exploration transformer
    python -m amslam_exploration.learning sample ...    # a checkpoint's fixed test sample

``segments`` holds the dataset's format (constants, the shard reader). The commands that run the
simulator (the dataset, the offline closed-loop eval, the close areas, the location prior) are in
:mod:`amslam_learning.exploration`: ``python -m amslam_learning.exploration dataset ...``.
"""
