"""The occupancy view of the semantic map (``/map``) and its grid geometry.

``/map`` (nav_msgs/OccupancyGrid) shows the post-processed navigable channel: 0 free, 100 not
navigable, -1 never observed. The semantic map alone cannot tell an observed obstacle (every
channel 0) from an unobserved cell (every channel 0 too), so "observed" is taken as: any channel
above 0 (something was predicted there) or the cell lies in the explored area.

Geometry of the grid messages (docs/conventions.md map frame): frame ``map`` with its origin at
the centre of the start cell (18, 18), ``x`` towards the start pose's right (map column + 1) and
``y`` towards its front (map row - 1). An OccupancyGrid's first data row is its lowest ``y``,
so ``/map`` stores the map rows bottom-up (:func:`to_grid_rows`); the amslam messages
(SemanticMap, ExploredArea) keep the map's own order, row 0 (the top) first.
"""

from __future__ import annotations

import numpy as np

from amslam_common.map_frame import CELL_SIZE_M, CENTER, GRID_SIZE

FREE = 0
OCCUPIED = 100
UNKNOWN = -1


def observed_cells(confidences: np.ndarray, explored: np.ndarray | None = None) -> np.ndarray:
    """``bool [G, G]``: cells with any confidence > 0 (``[C, G, G]``) or explored (> 0)."""
    seen = np.asarray(confidences).max(axis=0) > 0
    if explored is not None:
        seen |= np.asarray(explored) > 0
    return seen


def occupancy_grid(navigable: np.ndarray, observed: np.ndarray) -> np.ndarray:
    """``int8 [G, G]`` in map order: 0 where navigable, 100 observed but not, -1 otherwise."""
    nav = np.asarray(navigable, dtype=bool)
    out = np.full(nav.shape, UNKNOWN, dtype=np.int8)
    out[np.asarray(observed, dtype=bool)] = OCCUPIED
    out[nav] = FREE
    return out


def to_grid_rows(map_array: np.ndarray) -> np.ndarray:
    """A ``[G, G]`` map-order array in OccupancyGrid row order (bottom row first)."""
    return np.ascontiguousarray(np.asarray(map_array)[::-1])


def from_grid_rows(grid_array: np.ndarray) -> np.ndarray:
    """Inverse of :func:`to_grid_rows`."""
    return np.ascontiguousarray(np.asarray(grid_array)[::-1])


def grid_origin_m(size: int = GRID_SIZE, cell_m: float = CELL_SIZE_M) -> tuple[float, float]:
    """``(x, y)`` metres of the outer corner of cell ``[size - 1, 0]`` (the grid's origin).

    The start cell ``(size // 2, size // 2)`` has its centre at ``(0, 0)``.
    """
    centre = size // 2
    return -(centre + 0.5) * cell_m, -(size - 1 - centre + 0.5) * cell_m


def cell_centre_m(row: int, col: int) -> tuple[float, float]:
    """``(x, y)`` metres, in frame ``map``, of the centre of map cell ``(row, col)``."""
    return (col - CENTER) * CELL_SIZE_M, (CENTER - row) * CELL_SIZE_M
