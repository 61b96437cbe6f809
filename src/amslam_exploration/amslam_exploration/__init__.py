"""amslam_exploration: action augmentation, exploration policies, stop conditions (no rclpy).

Modules: ``augmentation``, ``policy``, ``driver``, ``budget``, ``coverage``,
``random_exploration``. See docs/mapping_planning.md.
"""
