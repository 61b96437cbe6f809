"""The navigation grid: which 0.25 m cells the agent may stand in, and which are connected.

Arrays are ``bool [ni, nj]`` indexed ``[i - origin[0], j - origin[1]]`` (see :class:`Scene`). A cell
is navigable when it is floor and no floor-blocking object (furniture, clutter on the floor, an
open door of something standing on the floor) overlaps its square.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from amslam_sim.world.geometry import GRID_M, HALF_CELL_M, Box
from amslam_sim.world.scene import Scene

AGENT_HEIGHT_M = 1.8  # boxes starting above this do not block the agent
_EPS = 1e-3


def cell_span(lo: float, hi: float) -> tuple[int, int]:
    """Cell indices [first, last] whose squares overlap [lo, hi] by more than a millimetre."""
    first = math.floor((lo + _EPS - HALF_CELL_M) / GRID_M) + 1
    last = math.ceil((hi - _EPS + HALF_CELL_M) / GRID_M) - 1
    return first, last


def blocked_cells(scene: Scene) -> np.ndarray:
    """bool [ni, nj]: cells covered by objects standing on the floor (open doors included)."""
    out = np.zeros(scene.floor.shape, dtype=bool)
    for obj in scene.objects.values():
        if obj.blocks_floor and obj.parent is None and not obj.is_picked_up:
            for box in obj.boxes:
                _mark(out, scene.origin, box)
    return out


def _mark(out: np.ndarray, origin: tuple[int, int], box: Box) -> None:
    if box.lo[2] >= AGENT_HEIGHT_M:
        return
    i0, i1 = cell_span(box.lo[0], box.hi[0])
    j0, j1 = cell_span(box.lo[1], box.hi[1])
    i0, i1 = max(i0 - origin[0], 0), min(i1 - origin[0], out.shape[0] - 1)
    j0, j1 = max(j0 - origin[1], 0), min(j1 - origin[1], out.shape[1] - 1)
    if i0 <= i1 and j0 <= j1:
        out[i0:i1 + 1, j0:j1 + 1] = True


def navigable(scene: Scene) -> np.ndarray:
    """bool [ni, nj]: floor cells not blocked by objects."""
    return scene.floor & ~blocked_cells(scene)


def is_free(grid: np.ndarray, origin: tuple[int, int], i: int, j: int) -> bool:
    a, b = i - origin[0], j - origin[1]
    return 0 <= a < grid.shape[0] and 0 <= b < grid.shape[1] and bool(grid[a, b])


def reachable(grid: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """bool [ni, nj]: cells 4-connected to ``start`` (array indices) through free cells."""
    seen = np.zeros_like(grid, dtype=bool)
    if not (0 <= start[0] < grid.shape[0] and 0 <= start[1] < grid.shape[1]) or not grid[start]:
        return seen
    seen[start] = True
    todo = deque([start])
    while todo:
        a, b = todo.popleft()
        for na, nb in ((a + 1, b), (a - 1, b), (a, b + 1), (a, b - 1)):
            if 0 <= na < grid.shape[0] and 0 <= nb < grid.shape[1] and grid[na, nb] \
                    and not seen[na, nb]:
                seen[na, nb] = True
                todo.append((na, nb))
    return seen


def components(grid: np.ndarray) -> int:
    """Number of 4-connected components of free cells."""
    left, n = grid.copy(), 0
    while left.any():
        i, j = (int(v) for v in np.argwhere(left)[0])
        start = (i, j)
        left &= ~reachable(grid, start)
        n += 1
    return n
