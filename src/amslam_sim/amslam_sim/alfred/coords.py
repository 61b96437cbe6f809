"""ALFRED's objectIds, coordinates and agent poses in the project's world frame.

AI2-THOR is y-up and the agent moves in its x-z plane (rotation 0 faces +z, 90 faces +x). The
project's world (docs/conventions.md) is x east, y north, z up with the same rotation semantics,
so an AI2-THOR point ``(X, Y, Z)`` is the world point ``(X, Z, Y - floor)``: world x = X, world
y = Z, and heights are measured from the floor of the floor plan (``floor`` = the agent's
TeleportFull ``y`` minus :data:`AGENT_Y_ABOVE_FLOOR`). Grid cell ``(i, j) = (round(X / 0.25),
round(Z / 0.25))``.

objectIds have the form ``Type|x|y|z`` (AI2-THOR position, metres); parts of an object add a
fifth field: ``Sink|x|y|z|SinkBasin`` is a SinkBasin, ``Apple|x|y|z|AppleSliced_2`` a slice
(:func:`object_type`, from :mod:`amslam_common.alfred_ids`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from amslam_common.alfred_ids import object_type as object_type  # re-exported
from amslam_sim.world.geometry import GRID_M, heading

AGENT_Y_ABOVE_FLOOR = 0.9009992  # AI2-THOR's agent y on a floor at height 0 (measured: mode)

Vec3 = tuple[float, float, float]


def thor_position(object_id: str) -> Vec3:
    """AI2-THOR ``(X, Y, Z)`` metres encoded in an objectId."""
    parts = object_id.split('|')
    return float(parts[1]), float(parts[2]), float(parts[3])


def to_world(thor: Vec3, floor: float) -> Vec3:
    """World ``(x, y, z)``: x east, y north, z up from the floor."""
    return thor[0], thor[2], thor[1] - floor


def _fmt(v: float) -> str:
    return f'{v:+06.2f}'


def format_id(type_name: str, thor: Vec3) -> str:
    """``Type|+x.xx|+y.yy|+z.zz`` as AI2-THOR writes objectIds (two decimals, signed)."""
    return '|'.join((type_name, *(_fmt(v) for v in thor)))


def floor_height(traj: Mapping[str, Any]) -> float:
    """Height of the floor of a trajectory's floor plan in AI2-THOR's y (metres)."""
    return float(traj['scene']['init_action']['y']) - AGENT_Y_ABOVE_FLOOR


def cell_of_thor(x: float, z: float) -> tuple[int, int]:
    return round(x / GRID_M), round(z / GRID_M)


@dataclass(frozen=True)
class GridPose:
    """Agent pose: cell (i, j), rotation (clockwise from north) and horizon, degrees."""

    i: int
    j: int
    rotation_deg: int
    horizon_deg: int


def start_pose(traj: dict[str, Any]) -> GridPose:
    """The agent's pose after ``init_action`` (TeleportFull)."""
    ia = traj['scene']['init_action']
    i, j = cell_of_thor(float(ia['x']), float(ia['z']))
    return GridPose(i, j, round(float(ia['rotation'])) % 360, round(float(ia['horizon'])))


def next_pose(pose: GridPose, action: str) -> GridPose:
    """The pose after a navigation action that succeeded (interactions keep the pose)."""
    i, j, r, h = pose.i, pose.j, pose.rotation_deg, pose.horizon_deg
    if action == 'MoveAhead':
        di, dj = heading(r)
        i, j = i + di, j + dj
    elif action == 'RotateLeft':
        r = (r - 90) % 360
    elif action == 'RotateRight':
        r = (r + 90) % 360
    elif action == 'LookUp':
        h -= 15
    elif action == 'LookDown':
        h += 15
    return GridPose(i, j, r, h)


def expert_poses(traj: dict[str, Any]) -> Iterator[tuple[GridPose, dict[str, Any]]]:
    """(pose before the action, low action) for each of the expert's low-level actions.

    Poses are replayed from ``init_action``: MoveAhead one cell along the heading (every expert
    action succeeded when ALFRED recorded it), rotations 90 degrees, LookUp / LookDown 15.
    """
    pose = start_pose(traj)
    for low in traj['plan']['low_actions']:
        yield pose, low
        pose = next_pose(pose, low['api_action']['action'])


def visited_cells(traj: dict[str, Any]) -> set[tuple[int, int]]:
    """Every cell the expert stands in (the start and the end included)."""
    pose = start_pose(traj)
    cells = {(pose.i, pose.j)}
    for low in traj['plan']['low_actions']:
        pose = next_pose(pose, low['api_action']['action'])
        cells.add((pose.i, pose.j))
    return cells


def interaction_target(low: dict[str, Any]) -> str:
    """The objectId an interaction's mask points at (PutObject: the receptacle), '' for moves."""
    api = low['api_action']
    if api['action'] == 'PutObject':
        return str(api.get('receptacleObjectId', ''))
    return str(api.get('objectId', ''))
