"""amslam_mapping: the Neural SLAM cores (no rclpy).

Modules: ``map_frame`` (poses and frame conversions), ``spatial_transformer`` (patch placement),
``neural_slam`` (SemanticMap, navigable post-processing), ``explored_area``, ``small_objects``
(observation store), ``local_predictor`` / ``detector`` (interfaces and ground-truth oracles),
``pipeline`` (per-frame facade). See docs/mapping_planning.md.
"""
