"""Reachability: from which poses can the agent interact with an object?

A pose (cell, rotation, horizon) *reaches* an object when, rendered from there, at least
``min_pixels`` pixels of the object are visible within the visibility distance (horizontal,
AI2-THOR's cylinder). For objects with a door sweep the pose must also stand outside the sweep
(so it can open them). Candidate poses are tried nearest first, facing the object, with the
horizon that points at it first, so the first answer usually costs one render.
"""

from __future__ import annotations

import math

import numpy as np

from amslam_sim.actions.interaction import in_sweep
from amslam_sim.render.drawlist import pack
from amslam_sim.render.renderer import CameraPose, PackedScene, Renderer
from amslam_sim.world import navigation
from amslam_sim.world.geometry import GRID_M, heading
from amslam_sim.world.scene import Pose, Scene, SceneObject

HORIZONS = (60, 45, 30, 15, 0, -15, -30)


def _footprint_distance(obj: SceneObject, x: float, y: float) -> float:
    b = obj.bbox
    dx = max(b.lo[0] - x, 0.0, x - b.hi[0])
    dy = max(b.lo[1] - y, 0.0, y - b.hi[1])
    return math.hypot(dx, dy)


def candidate_cells(scene: Scene, grid: np.ndarray, obj: SceneObject,
                    visibility_m: float) -> list[tuple[int, int]]:
    """Navigable cells within the visibility distance of the object's footprint, nearest first."""
    out = []
    for a, b in np.argwhere(grid):
        i, j = int(a) + scene.origin[0], int(b) + scene.origin[1]
        d = _footprint_distance(obj, i * GRID_M, j * GRID_M)
        if d <= visibility_m:
            out.append((d, i, j))
    return [(i, j) for _, i, j in sorted(out)]


def rotations_towards(obj: SceneObject, i: int, j: int) -> list[int]:
    """Rotations whose half-plane in front holds part of the object, best aligned first."""
    b, x, y = obj.bbox, i * GRID_M, j * GRID_M
    cx, cy = b.centre[0] - x, b.centre[1] - y
    scored = []
    for r in (0, 90, 180, 270):
        di, dj = heading(r)
        ahead = max(di * (b.hi[0] - x), di * (b.lo[0] - x)) + max(dj * (b.hi[1] - y),
                                                                  dj * (b.lo[1] - y))
        if ahead > 0:
            scored.append((-(di * cx + dj * cy), r))
    return [r for _, r in sorted(scored)]


def horizons_towards(obj: SceneObject, i: int, j: int, eye_m: float) -> list[int]:
    """Horizons ordered by how close they point to the object's centre."""
    b = obj.bbox
    dist = max(math.hypot(b.centre[0] - i * GRID_M, b.centre[1] - j * GRID_M), 1e-3)
    ideal = math.degrees(math.atan2(eye_m - b.centre[2], dist))
    return sorted(HORIZONS, key=lambda h: abs(h - ideal))


def reaches(renderer: Renderer, packed: PackedScene, obj: SceneObject, pose: Pose,
            visibility_m: float, min_pixels: int = 1) -> bool:
    x, y = pose.i * GRID_M, pose.j * GRID_M
    cam = CameraPose(x, y, renderer.config.eye_height_m, pose.rotation_deg, pose.horizon_deg)
    frame = renderer.render(packed, cam)
    sel = (frame.instance_ids == obj.instance_id) & (frame.reach <= visibility_m)
    return int(sel.sum()) >= min_pixels


def interaction_poses(scene: Scene, renderer: Renderer, object_id: str,
                      visibility_m: float = 1.5, limit: int = 1, min_pixels: int = 1,
                      start: tuple[int, int] | None = None, max_renders: int = 400,
                      packed: PackedScene | None = None) -> list[Pose]:
    """Up to ``limit`` poses from which the agent can interact with the object.

    ``start`` (a cell) restricts poses to cells reachable from it. An object that is not drawn
    (held, or in a closed receptacle) has no poses.
    """
    obj = scene.get(object_id)
    grid = navigation.navigable(scene)
    if start is not None:
        grid = navigation.reachable(grid, (start[0] - scene.origin[0], start[1] - scene.origin[1]))
    packed = pack(scene) if packed is None else packed
    if obj.instance_id not in set(packed.ids.tolist()):
        return []
    found: list[Pose] = []
    renders = 0
    for i, j in candidate_cells(scene, grid, obj, visibility_m):
        if in_sweep(obj, (i * GRID_M, j * GRID_M), scene):
            continue
        for r in rotations_towards(obj, i, j):
            for h in horizons_towards(obj, i, j, renderer.config.eye_height_m)[:4]:
                renders += 1
                if reaches(renderer, packed, obj, Pose(i, j, r, h), visibility_m, min_pixels):
                    found.append(Pose(i, j, r, h))
                    break
                if renders >= max_renders:
                    return found
            if len(found) >= limit:
                return found
    return found
