"""The paper's G x G map frame and the conversions to and from the simulator's world frame.

Conventions (docs/conventions.md):

- Map: G = 37 cells a side, 0.25 m cells, index ``[row, col]`` with row 0 at the top. The agent's
  start pose is the centre cell ``(18, 18)`` facing *up* (towards row 0).
- A map pose is ``(row, col, rot)`` with ``rot`` in {0, 90, 180, 270} degrees clockwise from up.
  Forward (drow, dcol): rot 0 -> (-1, 0), 90 -> (0, +1), 180 -> (+1, 0), 270 -> (0, -1).
  "Right" of a pose is the forward vector of ``rot + 90``.
- World: ``x`` east, ``y`` north (metres, 0.25 m grid), ``rotation_deg`` clockwise from north.
"""

from __future__ import annotations

from typing import NamedTuple

GRID_SIZE = 37
"""G: cells per side of the map."""
CELL_SIZE_M = 0.25
"""Edge of one map cell (and one MoveAhead), metres."""
CENTER = GRID_SIZE // 2
"""Row and column of the start cell (18)."""
ROTATIONS: tuple[int, ...] = (0, 90, 180, 270)

_FORWARD = {0: (-1, 0), 90: (0, 1), 180: (1, 0), 270: (0, -1)}


class MapPose(NamedTuple):
    """Agent pose in the map frame: cell ``(row, col)`` and rotation ``rot`` (deg, cw from up)."""

    row: int
    col: int
    rot: int


class WorldPose(NamedTuple):
    """Agent pose in the world frame: metres east/north and rotation (deg, cw from north)."""

    x: float
    y: float
    rotation_deg: int


def normalize_rotation(rot: int | float) -> int:
    """``rot`` (degrees, a multiple of 90 up to rounding) as one of 0, 90, 180, 270."""
    r = round(float(rot)) % 360
    if r % 90:
        raise ValueError(f'rotation must be a multiple of 90 degrees, got {rot}')
    return r


def forward_vector(rot: int) -> tuple[int, int]:
    """Unit (drow, dcol) step of MoveAhead for map rotation ``rot`` (deg)."""
    return _FORWARD[normalize_rotation(rot)]


def right_vector(rot: int) -> tuple[int, int]:
    """Unit (drow, dcol) to the agent's right for map rotation ``rot`` (deg)."""
    return _FORWARD[normalize_rotation(rot + 90)]


def in_bounds(row: int, col: int, size: int = GRID_SIZE) -> bool:
    """True when ``(row, col)`` is a cell of a ``size`` x ``size`` map."""
    return 0 <= row < size and 0 <= col < size


def _world_cells(value_m: float) -> int:
    return round(value_m / CELL_SIZE_M)


def world_to_map(pose: WorldPose | tuple[float, float, int],
                 start: WorldPose | tuple[float, float, int]) -> MapPose:
    """World pose -> map pose, given the episode's start pose (both in the world frame).

    ``fwd = dx sin r0 + dy cos r0``, ``right = dx cos r0 - dy sin r0`` with (dx, dy) the world
    displacement in cells; ``row = 18 - fwd``, ``col = 18 + right``, ``rot = (r - r0) mod 360``.
    The result may lie outside the grid (check with :func:`in_bounds`).
    """
    x, y, r = pose
    x0, y0, r0 = start
    r0 = normalize_rotation(r0)
    dx = _world_cells(x) - _world_cells(x0)
    dy = _world_cells(y) - _world_cells(y0)
    s, c = _SIN_COS[r0]
    fwd = dx * s + dy * c
    right = dx * c - dy * s
    return MapPose(CENTER - fwd, CENTER + right, normalize_rotation(r - r0))


def map_to_world(pose: MapPose | tuple[int, int, int],
                 start: WorldPose | tuple[float, float, int]) -> WorldPose:
    """Map pose -> world pose (the inverse of :func:`world_to_map` on grid positions).

    The returned ``x``/``y`` are on the 0.25 m grid anchored at the start cell.
    """
    row, col, rot = pose
    x0, y0, r0 = start
    r0 = normalize_rotation(r0)
    fwd = CENTER - row
    right = col - CENTER
    s, c = _SIN_COS[r0]
    dx = fwd * s + right * c
    dy = fwd * c - right * s
    x = (_world_cells(x0) + dx) * CELL_SIZE_M
    y = (_world_cells(y0) + dy) * CELL_SIZE_M
    return WorldPose(x, y, normalize_rotation(rot + r0))


def cell_to_world(row: int, col: int,
                  start: WorldPose | tuple[float, float, int]) -> tuple[float, float]:
    """World ``(x, y)`` metres of the centre of map cell ``(row, col)``."""
    w = map_to_world((row, col, 0), start)
    return w.x, w.y


# Exact integer sin/cos of the four rotations (no floating point in the conversions).
_SIN_COS = {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}


def step_pose(pose: MapPose | tuple[int, int, int], action: str) -> MapPose:
    """Map pose after a *successful* navigation action (MoveAhead / RotateLeft / RotateRight).

    Any other action (LookUp/LookDown, interactions, Stop) leaves the pose unchanged.
    """
    row, col, rot = pose
    if action == 'MoveAhead':
        fr, fc = forward_vector(rot)
        return MapPose(row + fr, col + fc, rot)
    if action == 'RotateRight':
        return MapPose(row, col, normalize_rotation(rot + 90))
    if action == 'RotateLeft':
        return MapPose(row, col, normalize_rotation(rot - 90))
    return MapPose(row, col, rot)


START_POSE = MapPose(CENTER, CENTER, 0)
"""The map pose of the episode start."""
