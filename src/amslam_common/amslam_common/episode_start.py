"""Which agent state starts the map: the rule every node of the graph applies the same way.

The map frame's start pose is the first agent state with ``step_count == 0`` after a reset (or
start-up). A later ``step_count == 0`` state after steps were seen is a new episode (the
simulator was reset). Nodes that track the agent in the map frame (planner, exploration,
execution) use :class:`EpisodeStart` so their map poses agree with mapping_node's.
"""

from __future__ import annotations

from amslam_common.map_frame import MapPose, WorldPose, world_to_map


class NoEpisodeStartError(RuntimeError):
    """No agent state with step_count 0 has been seen since the reset."""


class EpisodeStart:
    """Tracks the episode's start pose from the stream of agent states."""

    def __init__(self) -> None:
        self.start: WorldPose | None = None
        self.last_step = -1

    def reset(self) -> None:
        """Forget the start (the next step-0 state defines it)."""
        self.start = None
        self.last_step = -1

    def starts_episode(self, step_count: int) -> bool:
        """True when a state with this step count begins a new episode."""
        return step_count == 0 and (self.start is None or self.last_step > 0)

    def update(self, step_count: int, world_pose: WorldPose) -> bool:
        """Feed one agent state (in stamp order); True when it started a new episode."""
        new = self.starts_episode(step_count)
        if new:
            self.start = WorldPose(*world_pose)
        if self.start is not None:
            self.last_step = int(step_count)
        return new

    def to_map(self, world_pose: WorldPose) -> MapPose:
        """The map pose of a world pose of this episode."""
        if self.start is None:
            raise NoEpisodeStartError('no agent state with step_count 0 seen yet (no episode '
                                      'start): reset the simulator first')
        return world_to_map(world_pose, self.start)
