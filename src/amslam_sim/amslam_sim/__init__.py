"""amslam_sim: the ALFRED-style household simulator (pure Python + NumPy) and its benchmark.

Subpackages, bottom up; a module imports only from its own layer and the ones below
(``tests/sim/test_layers.py`` checks it):

- ``errors``: the simulator's error types.
- ``world``: the world model: geometry (boxes, the 0.25 m grid), scenes and objects, the object
  catalogue (affordances from :mod:`amslam_common.objects`, colours, what accepts what), shapes,
  the scene builder, the navigation grid, the agent's pose and moves.
- ``render``: the NumPy ray-box caster (:mod:`~amslam_sim.render.renderer`), draw lists, the
  top-down picture and the ground-truth semantic map.
- ``actions``: what actions do: interaction semantics, placement, shortest paths over (x, y, r),
  interaction poses and reachability.
- ``simulator``: :class:`~amslam_sim.simulator.Simulator`: a scene, the agent, ALFRED's actions,
  egocentric observations. It takes scenes from the layers above; it builds none itself.
- ``scenes``: procedural rooms and the train / valid_seen / valid_unseen / test_unseen splits.
- ``benchmark``: the provider registry (which splits exist), goal conditions, metrics, subgoals.
- ``expert``: the expert's demonstrations and the oracle navigation it serves.
- ``language``: step-by-step instructions and goal texts for the procedural tasks.
- ``tasks``: the procedural benchmark's task sampling and provider.
- ``alfred``: the ALFRED replica: ALFRED's data, fitted floor plans, tasks, replay, convert.
- ``session``: one benchmark episode at a time, as sim_node serves it (free of ROS).
- ``sim_node``: the ROS node. ``tools``: command-line entry points (``python -m
  amslam_sim.tools.sim_speed``, ``.expert``, ``.export_dataset``, ``.colour_baseline``,
  ``.appearance_grid``, ``.perception_dataset``).
"""
