"""Shortest paths over agent states (i, j, r): MoveAhead costs 1, RotateLeft / RotateRight 1.

The state graph is ALFRED's expert navigator's: 0.25 m cells of the navigation grid times the
four rotations. All costs are 1, so a breadth-first search from the start state gives exact
distances. Grids are ``bool [ni, nj]`` indexed ``[i - origin[0], j - origin[1]]`` (see
:mod:`amslam_sim.world.navigation`); rotations are degrees clockwise from north.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from amslam_sim.world.geometry import heading

UNREACHED = -1
_STEPS = {r // 90: heading(r) for r in (0, 90, 180, 270)}


@dataclass
class DistanceField:
    """Distances from one start state: ``dist[a, b, k]`` (int32, -1 unreachable) for cell
    ``(a + origin[0], b + origin[1])`` and rotation ``90 k``."""

    dist: np.ndarray
    origin: tuple[int, int]
    start: tuple[int, int, int]

    def cost(self, i: int, j: int, rotation_deg: int) -> int:
        """Actions from the start to (i, j, r); -1 when unreachable or off the grid."""
        a, b = i - self.origin[0], j - self.origin[1]
        if not (0 <= a < self.dist.shape[0] and 0 <= b < self.dist.shape[1]):
            return UNREACHED
        return int(self.dist[a, b, (rotation_deg % 360) // 90])

    def cell_reached(self) -> np.ndarray:
        """bool [ni, nj]: cells reachable in some rotation."""
        return np.asarray((self.dist >= 0).any(axis=2))

    def actions_to(self, i: int, j: int, rotation_deg: int) -> list[str]:
        """The actions of a shortest path to (i, j, r) (ValueError when unreachable). Walking
        back from the goal, a MoveAhead is preferred to a turn when both are shortest."""
        d = self.cost(i, j, rotation_deg)
        if d < 0:
            raise ValueError(f'state ({i}, {j}, {rotation_deg}) is not reachable')
        a, b, k = i - self.origin[0], j - self.origin[1], (rotation_deg % 360) // 90
        dist = self.dist
        out: list[str] = []
        while d > 0:
            da, db = _STEPS[k]
            pa, pb = a - da, b - db
            if 0 <= pa < dist.shape[0] and 0 <= pb < dist.shape[1] and dist[pa, pb, k] == d - 1:
                out.append('MoveAhead')
                a, b = pa, pb
            elif dist[a, b, (k + 1) % 4] == d - 1:
                out.append('RotateLeft')
                k = (k + 1) % 4
            else:
                out.append('RotateRight')
                k = (k - 1) % 4
            d -= 1
        out.reverse()
        return out


def distances(grid: np.ndarray, origin: tuple[int, int], start: tuple[int, int, int],
              blocked: set[tuple[int, int]] | frozenset[tuple[int, int]] = frozenset(),
              ) -> DistanceField:
    """Breadth-first search from ``start = (i, j, rotation_deg)`` over free cells of ``grid``
    (cells in ``blocked`` are treated as occupied; the start cell is always allowed), one
    wavefront per cost level over the whole state array."""
    ni, nj = grid.shape
    free = grid.astype(bool).copy()
    for i, j in blocked:
        a, b = i - origin[0], j - origin[1]
        if 0 <= a < ni and 0 <= b < nj:
            free[a, b] = False
    dist = np.full((ni, nj, 4), UNREACHED, dtype=np.int32)
    a0, b0, k0 = start[0] - origin[0], start[1] - origin[1], (start[2] % 360) // 90
    field = DistanceField(dist, origin, (start[0], start[1], start[2] % 360))
    if not (0 <= a0 < ni and 0 <= b0 < nj):
        return field
    free[a0, b0] = True
    free4 = np.repeat(free[:, :, None], 4, axis=2)
    seen = np.zeros((ni, nj, 4), dtype=bool)
    front = np.zeros((ni, nj, 4), dtype=bool)
    front[a0, b0, k0] = True
    seen |= front
    dist[front] = 0
    level = 0
    while front.any():
        level += 1
        nxt = np.roll(front, 1, axis=2) | np.roll(front, -1, axis=2)  # turns
        for k, (da, db) in _STEPS.items():  # MoveAhead in each rotation
            layer = front[:, :, k]
            moved = np.zeros_like(layer)
            src = layer[max(0, -da):ni - max(0, da), max(0, -db):nj - max(0, db)]
            moved[max(0, da):ni - max(0, -da), max(0, db):nj - max(0, -db)] = src
            nxt[:, :, k] |= moved
        nxt &= free4 & ~seen
        dist[nxt] = level
        seen |= nxt
        front = nxt
    return field


def horizon_actions(current_deg: int, target_deg: int, step_deg: int = 15) -> list[str]:
    """LookDown / LookUp actions from one horizon to another (positive looks down)."""
    n = (target_deg - current_deg) // step_deg
    return ['LookDown'] * n if n > 0 else ['LookUp'] * (-n)
