"""Cell bookkeeping for the procedural generator: what is taken, what must stay free.

A room of ``nx`` x ``ny`` cells has cell (i, j) centred at (0.25 i, 0.25 j); its walls run along
the outer cell edges. Rectangles of cells are half-open ``(i0, j0, i1, j1)``. Furniture footprints
follow cell edges, so the agent's cells touch furniture faces exactly (door sweeps are whole cells).
Walls are named by compass side: 'S' (j = 0 row, furniture there faces north, 0 deg), 'N'
(faces 180), 'W' (faces 90), 'E' (faces 270).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from amslam_sim.world.geometry import GRID_M, HALF_CELL_M
from amslam_sim.world.navigation import reachable

FREE, BLOCKED, KEEP = 0, 1, 2
WALLS = ('S', 'N', 'W', 'E')
WALL_FACING = {'S': 0, 'N': 180, 'W': 90, 'E': 270}
INSET = 0.005  # metres between a footprint and its cell edges


@dataclass(frozen=True)
class CellRect:
    i0: int
    j0: int
    i1: int
    j1: int

    @property
    def footprint(self) -> tuple[float, float, float, float]:
        """World rectangle (x0, y0, x1, y1) of the cells, inset by INSET."""
        return ((self.i0 * GRID_M - HALF_CELL_M) + INSET, (self.j0 * GRID_M - HALF_CELL_M) + INSET,
                (self.i1 * GRID_M - HALF_CELL_M) - INSET, (self.j1 * GRID_M - HALF_CELL_M) - INSET)

    @property
    def cells(self) -> tuple[slice, slice]:
        return slice(self.i0, self.i1), slice(self.j0, self.j1)

    def grown(self, n: int) -> CellRect:
        return CellRect(self.i0 - n, self.j0 - n, self.i1 + n, self.j1 + n)


class FloorPlan:
    """Occupancy of the room's cells during generation: FREE, BLOCKED or KEEP (must stay free)."""

    def __init__(self, nx: int, ny: int) -> None:
        self.nx, self.ny = nx, ny
        self.occ = np.zeros((nx, ny), dtype=np.int8)
        self.height = np.zeros((nx, ny))  # tallest furniture over each cell (metres)

    # -- geometry -------------------------------------------------------------------------------
    def inside(self, r: CellRect) -> bool:
        return 0 <= r.i0 < r.i1 <= self.nx and 0 <= r.j0 < r.j1 <= self.ny

    def clip(self, r: CellRect) -> CellRect | None:
        c = CellRect(max(r.i0, 0), max(r.j0, 0), min(r.i1, self.nx), min(r.j1, self.ny))
        return c if c.i0 < c.i1 and c.j0 < c.j1 else None

    def wall_length(self, wall: str) -> int:
        return self.nx if wall in 'SN' else self.ny

    def wall_rect(self, wall: str, t: int, length: int, depth: int) -> CellRect:
        """Cells of a unit against a wall, starting ``t`` cells along it."""
        if wall == 'S':
            return CellRect(t, 0, t + length, depth)
        if wall == 'N':
            return CellRect(t, self.ny - depth, t + length, self.ny)
        if wall == 'W':
            return CellRect(0, t, depth, t + length)
        return CellRect(self.nx - depth, t, self.nx, t + length)

    @staticmethod
    def front_rect(r: CellRect, facing_deg: int, rows: int) -> CellRect:
        """The ``rows`` cells deep strip in front of a unit facing ``facing_deg``."""
        if facing_deg == 0:
            return CellRect(r.i0, r.j1, r.i1, r.j1 + rows)
        if facing_deg == 180:
            return CellRect(r.i0, r.j0 - rows, r.i1, r.j0)
        if facing_deg == 90:
            return CellRect(r.i1, r.j0, r.i1 + rows, r.j1)
        return CellRect(r.i0 - rows, r.j0, r.i0, r.j1)

    # -- state ----------------------------------------------------------------------------------
    def all_free(self, r: CellRect) -> bool:
        return self.inside(r) and bool((self.occ[r.cells] == FREE).all())

    def not_blocked(self, r: CellRect) -> bool:
        return self.inside(r) and bool((self.occ[r.cells] != BLOCKED).all())

    def connected_without(self, r: CellRect) -> bool:
        """True when blocking ``r`` leaves all non-blocked cells in one 4-connected component."""
        free = self.occ != BLOCKED
        free[r.cells] = False
        if not free.any():
            return False
        start = tuple(int(v) for v in np.argwhere(free)[0])
        return int(reachable(free, start).sum()) == int(free.sum())  # type: ignore[arg-type]

    def can_place(self, r: CellRect, keep: list[CellRect]) -> bool:
        """Cells free, the keep-free strips inside the room and not blocked, room connected."""
        if not self.all_free(r):
            return False
        for k in keep:
            if not self.not_blocked(k) or _overlap(k, r):
                return False
        return self.connected_without(r)

    def place(self, r: CellRect, keep: list[CellRect], height: float) -> None:
        self.occ[r.cells] = BLOCKED
        self.height[r.cells] = np.maximum(self.height[r.cells], height)
        for k in keep:
            sub = self.occ[k.cells]
            sub[sub == FREE] = KEEP

    def keep(self, r: CellRect) -> None:
        c = self.clip(r)
        if c is not None:
            sub = self.occ[c.cells]
            sub[sub == FREE] = KEEP

    def free_cells(self) -> np.ndarray:
        """[K, 2] cells that are FREE (not blocked, not kept)."""
        return np.argwhere(self.occ == FREE)


def _overlap(a: CellRect, b: CellRect) -> bool:
    return a.i0 < b.i1 and b.i0 < a.i1 and a.j0 < b.j1 and b.j0 < a.j1
