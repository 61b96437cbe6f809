"""Interaction poses for the expert: where to stand, face and look to act on an object.

Candidates are states (cell, rotation, horizon) whose cell the agent can reach and lies within
the visibility distance of the object's footprint, outside the object's door sweep. They are
ordered by cost from the agent's current state: shortest-path actions to (cell, rotation)
(:mod:`amslam_sim.actions.pathfinding`) plus one per 15 degree horizon step, ties broken by how
close the horizon points to the object. A cheap geometric test (is the box inside the 60 degree
frustum, within reach?) drops most candidates; the rest are checked by rendering a small image
(``probe_px`` square, same field of view) for pixels of the object within the visibility
distance. Whether the interaction really succeeds is for the caller to try in the simulator.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from amslam_sim.actions.interaction import in_sweep, sweep_rect
from amslam_sim.actions.pathfinding import DistanceField
from amslam_sim.render.drawlist import pack
from amslam_sim.render.renderer import CameraConfig, CameraPose, PackedScene, Renderer
from amslam_sim.world.geometry import GRID_M, heading
from amslam_sim.world.scene import Pose, Scene, SceneObject

HORIZONS: tuple[int, ...] = (60, 45, 30, 15, 0, -15, -30)
HALF_FOV_DEG = 30.0
_MARGIN_DEG = 1.0


@dataclass(frozen=True)
class Candidate:
    pose: Pose
    cost: int


def _forward_lateral(r: int, x: float, y: float, b_lo: tuple[float, ...],
                     b_hi: tuple[float, ...]) -> tuple[float, float, float, float]:
    """The box's footprint in the agent's frame: forward range and lateral range (metres)."""
    if r == 0:
        return b_lo[1] - y, b_hi[1] - y, b_lo[0] - x, b_hi[0] - x
    if r == 180:
        return y - b_hi[1], y - b_lo[1], x - b_hi[0], x - b_lo[0]
    if r == 90:
        return b_lo[0] - x, b_hi[0] - x, y - b_hi[1], y - b_lo[1]
    return x - b_hi[0], x - b_lo[0], b_lo[1] - y, b_hi[1] - y


def in_frustum(obj: SceneObject, i: int, j: int, r: int, h: int, eye_m: float,
               reach_m: float) -> bool:
    """Necessary condition for seeing the object's bounding box from a pose within reach."""
    b = obj.bbox
    x, y = i * GRID_M, j * GRID_M
    f0, f1, l0, l1 = _forward_lateral(r, x, y, b.lo, b.hi)
    f0 = max(f0, 0.02)
    if f1 <= f0:
        return False
    near = math.hypot(max(b.lo[0] - x, 0.0, x - b.hi[0]), max(b.lo[1] - y, 0.0, y - b.hi[1]))
    if near > reach_m:
        return False
    lat = [math.degrees(math.atan2(lv, fv)) for lv in (l0, l1) for fv in (f0, f1)]
    lim = HALF_FOV_DEG + _MARGIN_DEG
    if max(lat) < -lim or min(lat) > lim:
        return False
    f_far = min(f1, reach_m + 0.5)
    down = [math.degrees(math.atan2(eye_m - z, fv)) for z in (b.lo[2], b.hi[2])
            for fv in (f0, max(f_far, f0))]
    return not (max(down) < h - lim or min(down) > h + lim)


def _frustum_mask(lo: np.ndarray, hi: np.ndarray, x: np.ndarray, y: np.ndarray, r: int,
                  eye_m: float, reach_m: float) -> np.ndarray:
    """bool [K, len(HORIZONS)]: :func:`in_frustum` for K cells at one rotation (vectorised)."""
    if r == 0:
        f0, f1, l0, l1 = lo[1] - y, hi[1] - y, lo[0] - x, hi[0] - x
    elif r == 180:
        f0, f1, l0, l1 = y - hi[1], y - lo[1], x - hi[0], x - lo[0]
    elif r == 90:
        f0, f1, l0, l1 = lo[0] - x, hi[0] - x, y - hi[1], y - lo[1]
    else:
        f0, f1, l0, l1 = x - hi[0], x - lo[0], lo[1] - y, hi[1] - y
    f0 = np.maximum(f0, 0.02)
    near = np.hypot(np.maximum(np.maximum(lo[0] - x, x - hi[0]), 0.0),
                    np.maximum(np.maximum(lo[1] - y, y - hi[1]), 0.0))
    ok = (f1 > f0) & (near <= reach_m)
    f1 = np.maximum(f1, f0)
    lim = HALF_FOV_DEG + _MARGIN_DEG
    lat = np.degrees(np.stack([np.arctan2(lv, fv) for lv in (l0, l1) for fv in (f0, f1)]))
    ok &= ~((lat.max(axis=0) < -lim) | (lat.min(axis=0) > lim))
    f_far = np.maximum(np.minimum(f1, reach_m + 0.5), f0)
    down = np.degrees(np.stack([np.arctan2(eye_m - z, fv) for z in (lo[2], hi[2])
                                for fv in (f0, f_far)]))
    hs = np.array(HORIZONS, dtype=float)[None, :]
    vis = ~((down.max(axis=0)[:, None] < hs - lim) | (down.min(axis=0)[:, None] > hs + lim))
    return ok[:, None] & vis


def _in_front(obj: SceneObject, scene: Scene, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """bool [K]: positions beyond the front face of an object with a door (all True when it
    has none)."""
    if sweep_rect(obj, scene) is None:
        return np.ones(len(x), dtype=bool)
    b = obj.closed_bbox
    nx, ny = heading(obj.facing_deg)
    if nx > 0:
        return x > b.hi[0]
    if nx < 0:
        return x < b.lo[0]
    if ny > 0:
        return y > b.hi[1]
    return y < b.lo[1]


def candidates(scene: Scene, obj: SceneObject, field: DistanceField, horizon_deg: int,
               eye_m: float, reach_m: float, check_sweep: bool) -> list[Candidate]:
    """Geometrically plausible interaction states, cheapest first (ties: the horizon closest
    to the one pointing at the object's centre)."""
    cells = np.argwhere(field.cell_reached())
    if not len(cells):
        return []
    b = obj.bbox
    lo, hi = np.array(b.lo), np.array(b.hi)
    i = cells[:, 0] + scene.origin[0]
    j = cells[:, 1] + scene.origin[1]
    x, y = i * GRID_M, j * GRID_M
    near = np.hypot(np.maximum.reduce([lo[0] - x, np.zeros_like(x), x - hi[0]]),
                    np.maximum.reduce([lo[1] - y, np.zeros_like(y), y - hi[1]]))
    keep = near <= reach_m
    if check_sweep:
        keep &= np.array([not in_sweep(obj, (float(a), float(c)), scene)
                          for a, c in zip(x, y, strict=True)])
        front = keep & _in_front(obj, scene, x, y)
        if front.any():  # a door is opened from in front of it
            keep = front
    cells, i, j, x, y = cells[keep], i[keep], j[keep], x[keep], y[keep]
    c = b.centre
    ideal = np.degrees(np.arctan2(eye_m - c[2], np.maximum(np.hypot(c[0] - x, c[1] - y), 1e-3)))
    hs = np.array(HORIZONS)
    out: list[tuple[int, float, int, int, int, int]] = []
    for r in (0, 90, 180, 270):
        nav = field.dist[cells[:, 0], cells[:, 1], r // 90]
        vis = _frustum_mask(lo, hi, x, y, r, eye_m, reach_m) & (nav >= 0)[:, None]
        for k, h in np.argwhere(vis):
            out.append((int(nav[k]) + abs(int(hs[h]) - horizon_deg) // 15,
                        abs(float(hs[h]) - float(ideal[k])), int(i[k]), int(j[k]), r,
                        int(hs[h])))
    out.sort(key=lambda t: (t[0], t[1]))
    return [Candidate(Pose(ci, cj, r, h), cost) for cost, _, ci, cj, r, h in out]


class PoseProbe:
    """Low-resolution visibility checks (same camera model, ``probe_px`` square)."""

    def __init__(self, camera: CameraConfig, probe_px: int = 100) -> None:
        self.renderer = Renderer(CameraConfig(probe_px, probe_px, camera.fov_deg,
                                              camera.eye_height_m, camera.near_m))
        self._packed: tuple[int, int, PackedScene] | None = None

    def packed(self, scene: Scene) -> PackedScene:
        key = (id(scene), scene.version)
        if self._packed is None or self._packed[:2] != key:
            self._packed = (*key, pack(scene))
        return self._packed[2]

    def pixels(self, scene: Scene, obj: SceneObject, pose: Pose, reach_m: float) -> int:
        """Pixels of the object seen within reach from a pose, in the probe image."""
        cam = CameraPose(pose.i * GRID_M, pose.j * GRID_M, self.renderer.config.eye_height_m,
                         pose.rotation_deg, pose.horizon_deg)
        frame = self.renderer.render(self.packed(scene), cam)
        return int(((frame.instance_ids == obj.instance_id) & (frame.reach <= reach_m)).sum())

    def drawn(self, scene: Scene, obj: SceneObject) -> bool:
        return bool(np.any(self.packed(scene).ids == obj.instance_id))


def visible_poses(scene: Scene, probe: PoseProbe, obj: SceneObject, field: DistanceField,
                  horizon_deg: int, reach_m: float, check_sweep: bool,
                  exclude: set[Pose] | None = None, max_renders: int = 400,
                  min_pixels: int = 1) -> Iterator[Candidate]:
    """Candidates from which the probe sees the object, cheapest first."""
    if not probe.drawn(scene, obj):
        return
    exclude = exclude or set()
    eye = probe.renderer.config.eye_height_m
    renders = 0
    for cand in candidates(scene, obj, field, horizon_deg, eye, reach_m, check_sweep):
        if cand.pose in exclude:
            continue
        if renders >= max_renders:
            return
        renders += 1
        if probe.pixels(scene, obj, cand.pose, reach_m) >= min_pixels:
            yield cand
