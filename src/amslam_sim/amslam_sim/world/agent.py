"""The agent's state and its navigation actions (grid moves, 90 degree turns, 15 degree tilts)."""

from __future__ import annotations

from dataclasses import dataclass

from amslam_sim.world.geometry import GRID_M, heading


@dataclass(frozen=True)
class AgentState:
    """Agent pose and episode counters.

    ``x``, ``y``: world metres (a cell centre); ``rotation_deg`` in {0, 90, 180, 270} clockwise
    from north; ``horizon_deg`` in [-30, 60], positive looks down. ``held_object`` is an objectId.
    ``done_reason``: '' while running, else 'max_steps' or 'max_failures'.
    """

    x: float
    y: float
    rotation_deg: int
    horizon_deg: int
    held_object: str | None
    held_type: str | None
    step_count: int
    failure_count: int
    done: bool
    done_reason: str = ''

    @property
    def cell(self) -> tuple[int, int]:
        return round(self.x / GRID_M), round(self.y / GRID_M)


@dataclass
class AgentPose:
    """Mutable pose the simulator keeps: cell, rotation, horizon."""

    i: int
    j: int
    rotation_deg: int
    horizon_deg: int

    @property
    def xy(self) -> tuple[float, float]:
        return self.i * GRID_M, self.j * GRID_M

    def ahead(self) -> tuple[int, int]:
        di, dj = heading(self.rotation_deg)
        return self.i + di, self.j + dj

    def turned(self, delta_deg: int) -> int:
        return (self.rotation_deg + delta_deg) % 360
