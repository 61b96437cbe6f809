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
