"""amslam_planning: waypoints, Dijkstra and the horizon search of the online planner (no rclpy).

Modules: ``waypoints``, ``dijkstra``, ``horizon_search``, ``online_planner``, ``errors``.
See docs/mapping_planning.md.
"""
