"""Ground-truth top-down semantic map around the start pose, in the paper's map frame.

``bool [C, G, G]`` with C = ``len(MAP_CHANNELS)`` (the 20 large types, then navigable), G = 37,
0.25 m cells; the start pose is the centre cell (18, 18) facing up (docs/conventions.md). A
large-type channel is set where the object's footprint (in its current state: open doors
included) covers the cell; ``SinkBasin`` draws into ``Sink``, ``BathtubBasin`` into ``Bathtub``.
The navigable channel is the simulator's navigation grid; cells outside the room are all False.
"""

from __future__ import annotations

import numpy as np

from amslam_common.vocabulary import MAP_CHANNELS, NAVIGABLE_CHANNEL, map_channel
from amslam_sim.render.drawlist import is_hidden
from amslam_sim.world import navigation
from amslam_sim.world.scene import Pose, Scene

GRID = 37
CENTRE = GRID // 2
_SIN = {0: 0, 90: 1, 180: 0, 270: -1}
_COS = {0: 1, 90: 0, 180: -1, 270: 0}


def map_to_world_cells(start: Pose, size: int = GRID) -> tuple[np.ndarray, np.ndarray]:
    """World cell indices ``(i, j)``, each int [G, G], of every map cell ``[row, col]``."""
    r0 = start.rotation_deg % 360
    s, c = _SIN[r0], _COS[r0]
    centre = size // 2
    rows, cols = np.mgrid[0:size, 0:size]
    fwd, right = centre - rows, cols - centre
    di = fwd * s + right * c
    dj = fwd * c - right * s
    return start.i + di, start.j + dj


def world_to_map_cell(start: Pose, i: int, j: int, size: int = GRID) -> tuple[int, int]:
    """Map ``(row, col)`` of world cell ``(i, j)`` (may lie outside the grid)."""
    r0 = start.rotation_deg % 360
    s, c = _SIN[r0], _COS[r0]
    dx, dy = i - start.i, j - start.j
    fwd, right = dx * s + dy * c, dx * c - dy * s
    return size // 2 - fwd, size // 2 + right


def semantic_map(scene: Scene, start: Pose | None = None, size: int = GRID) -> np.ndarray:
    """bool [len(MAP_CHANNELS), size, size] around ``start`` (default: the scene's start)."""
    start = start or scene.agent_start
    wi, wj = map_to_world_cells(start, size)
    out = np.zeros((len(MAP_CHANNELS), size, size), dtype=bool)
    grid = navigation.navigable(scene)
    a, b = wi - scene.origin[0], wj - scene.origin[1]
    inside = (a >= 0) & (a < grid.shape[0]) & (b >= 0) & (b < grid.shape[1])
    nav = np.zeros((size, size), dtype=bool)
    nav[inside] = grid[a[inside], b[inside]]
    out[NAVIGABLE_CHANNEL] = nav
    for obj in scene.objects.values():
        ch = map_channel(obj.object_type)
        if ch is None or is_hidden(scene, obj):
            continue
        for box in obj.boxes:
            i0, i1 = navigation.cell_span(box.lo[0], box.hi[0])
            j0, j1 = navigation.cell_span(box.lo[1], box.hi[1])
            out[ch] |= (wi >= i0) & (wi <= i1) & (wj >= j0) & (wj <= j1)
    return out


# -- egocentric patches ---------------------------------------------------------------------------
PATCH_DEPTH, PATCH_WIDTH = 10, 7
"""The local patch of the Neural SLAM predictor: the agent's row and 9 ahead, 3 on each side."""


def semantic_raster(scene: Scene, grid: np.ndarray | None = None) -> np.ndarray:
    """bool [len(MAP_CHANNELS), ni, nj] over the scene's floor grid (``[i - origin_i, j -
    origin_j]``, like :func:`amslam_sim.world.navigation.navigable`): the large types'
    footprints (as in :func:`semantic_map`) and the navigable grid (``grid``, default computed)."""
    ni, nj = scene.floor.shape
    out = np.zeros((len(MAP_CHANNELS), ni, nj), dtype=bool)
    out[NAVIGABLE_CHANNEL] = navigation.navigable(scene) if grid is None else grid
    oi, oj = scene.origin
    for obj in scene.objects.values():
        ch = map_channel(obj.object_type)
        if ch is None or is_hidden(scene, obj):
            continue
        for box in obj.boxes:
            i0, i1 = navigation.cell_span(box.lo[0], box.hi[0])
            j0, j1 = navigation.cell_span(box.lo[1], box.hi[1])
            out[ch, max(i0 - oi, 0):max(i1 - oi + 1, 0), max(j0 - oj, 0):max(j1 - oj + 1, 0)] = 1
    return out


def patch_cells(i: int, j: int, rotation_deg: int) -> tuple[np.ndarray, np.ndarray]:
    """World cells ``(i, j)``, int [10, 7] each, of the egocentric patch of an agent at cell
    ``(i, j)`` facing ``rotation_deg``: row 9 is the agent's row, row 0 nine cells ahead, column
    3 the agent's column, column 0 three cells to its left (the local predictor's layout)."""
    r = rotation_deg % 360
    s, c = _SIN[r], _COS[r]
    rows, cols = np.mgrid[0:PATCH_DEPTH, 0:PATCH_WIDTH]
    fwd, right = PATCH_DEPTH - 1 - rows, cols - PATCH_WIDTH // 2
    return i + fwd * s + right * c, j + fwd * c - right * s


def local_patch(raster: np.ndarray, origin: tuple[int, int], i: int, j: int,
                rotation_deg: int) -> np.ndarray:
    """bool [C, 10, 7]: the ground-truth egocentric patch cut from a :func:`semantic_raster`
    (cells outside the raster are all False)."""
    wi, wj = patch_cells(i, j, rotation_deg)
    a, b = wi - origin[0], wj - origin[1]
    inside = (a >= 0) & (a < raster.shape[1]) & (b >= 0) & (b < raster.shape[2])
    out = np.zeros((raster.shape[0], PATCH_DEPTH, PATCH_WIDTH), dtype=bool)
    out[:, inside] = raster[:, a[inside], b[inside]]
    return out
