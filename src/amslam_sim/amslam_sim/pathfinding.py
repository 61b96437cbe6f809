"""Shortest paths over agent states (i, j, r): MoveAhead costs 1, RotateLeft / RotateRight 1.

The state graph is ALFRED's expert navigator's: 0.25 m cells of the navigation grid times the
four rotations. All costs are 1, so a breadth-first search from the start state gives exact
distances. Grids are ``bool [ni, nj]`` indexed ``[i - origin[0], j - origin[1]]`` (see
:mod:`amslam_sim.navigation`); rotations are degrees clockwise from north.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from amslam_sim.geometry import heading

UNREACHED = -1
_STEPS = {r // 90: heading(r) for r in (0, 90, 180, 270)}


@dataclass
class DistanceField:
    """Distances from one start state: ``dist[a, b, k]`` (int32, -1 unreachable) for cell
    ``(a + origin[0], b + origin[1])`` and rotation ``90 k``; ``parent`` holds the flat index of
    the predecessor state and ``via`` the action index (0 MoveAhead, 1 RotateLeft,
    2 RotateRight) that led to each state."""

    dist: np.ndarray
    parent: np.ndarray
    via: np.ndarray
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
        return (self.dist >= 0).any(axis=2)

    def actions_to(self, i: int, j: int, rotation_deg: int) -> list[str]:
        """The actions of a shortest path to (i, j, r) (ValueError when unreachable)."""
        if self.cost(i, j, rotation_deg) < 0:
            raise ValueError(f'state ({i}, {j}, {rotation_deg}) is not reachable')
        shape = self.dist.shape
        k = np.ravel_multi_index((i - self.origin[0], j - self.origin[1],
                                  (rotation_deg % 360) // 90), shape)
        out: list[str] = []
        names = ('MoveAhead', 'RotateLeft', 'RotateRight')
        while self.parent.flat[k] >= 0:
            out.append(names[int(self.via.flat[k])])
            k = int(self.parent.flat[k])
        out.reverse()
        return out


def distances(grid: np.ndarray, origin: tuple[int, int], start: tuple[int, int, int],
              blocked: set[tuple[int, int]] | frozenset[tuple[int, int]] = frozenset(),
              ) -> DistanceField:
    """Breadth-first search from ``start = (i, j, rotation_deg)`` over free cells of ``grid``
    (cells in ``blocked`` are treated as occupied). The start cell itself is always allowed."""
    ni, nj = grid.shape
    free = grid.copy()
    for i, j in blocked:
        a, b = i - origin[0], j - origin[1]
        if 0 <= a < ni and 0 <= b < nj:
            free[a, b] = False
    dist = np.full((ni, nj, 4), UNREACHED, dtype=np.int32)
    parent = np.full((ni, nj, 4), -1, dtype=np.int64)
    via = np.zeros((ni, nj, 4), dtype=np.int8)
    a0, b0, k0 = start[0] - origin[0], start[1] - origin[1], (start[2] % 360) // 90
    field = DistanceField(dist, parent, via, origin, (start[0], start[1], start[2] % 360))
    if not (0 <= a0 < ni and 0 <= b0 < nj):
        return field
    free[a0, b0] = True
    dist[a0, b0, k0] = 0
    todo = deque([(a0, b0, k0)])
    while todo:
        a, b, k = todo.popleft()
        d = dist[a, b, k] + 1
        here = (a * nj + b) * 4 + k
        da, db = _STEPS[k]
        for na, nb, nk, act in ((a + da, b + db, k, 0), (a, b, (k - 1) % 4, 1),
                                (a, b, (k + 1) % 4, 2)):
            if 0 <= na < ni and 0 <= nb < nj and free[na, nb] and dist[na, nb, nk] < 0:
                dist[na, nb, nk] = d
                parent[na, nb, nk] = here
                via[na, nb, nk] = act
                todo.append((na, nb, nk))
    return field


def horizon_actions(current_deg: int, target_deg: int, step_deg: int = 15) -> list[str]:
    """LookDown / LookUp actions from one horizon to another (positive looks down)."""
    n = (target_deg - current_deg) // step_deg
    return ['LookDown'] * n if n > 0 else ['LookUp'] * (-n)
