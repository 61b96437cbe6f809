"""amslam_sim: the ALFRED-style household simulator (pure Python + NumPy) and its benchmark.

World core (see docs/sim_api.md):

- ``simulator``: Simulator, SimConfig, StepResult, Observation, AgentState (via ``agent``).
- ``scene``, ``geometry``, ``catalogue``: the world model, boxes / surfaces / grid, object types.
- ``scene_builder``, ``shapes``: building scenes (procedural or from data) and object shapes.
- ``procedural``, ``splits``, ``rooms``, ``furnish``, ``counters``, ``layout``, ``populate``:
  procedural rooms and the train / valid_seen / valid_unseen / test_unseen splits.
- ``render``, ``drawlist``, ``topdown``: the NumPy ray-box caster and the top-down picture.
- ``interaction``, ``placement``, ``navigation``, ``reachability``: action semantics.
- ``bench``: ``python -m amslam_sim.bench`` measures step + render speed.
"""
