"""Footprints of open receptacles (sinks, bathtubs) from where ALFRED's experts saw them.

Every expert interaction with a fixed object records the box its mask covered in the expert's
300 x 300 frame. For a basin, whose opening is a horizontal rim, the box's edges that do not
touch the frame's border are cast back onto the rim's plane from the expert's camera: the bottom
edge gives the near rim, the top edge the far rim, the side edges (at the box's middle row) the
two sides. The median of each over all views is the basin's footprint.

ALFRED's camera: 60 degree field of view, 1.576 m above the floor (the experts' mask boxes of
picked-up objects fit a camera 1.58 m high; AI2-THOR puts it 0.675 m above the agent's centre).
"""

from __future__ import annotations

import math
import statistics

from amslam_sim.alfred.coords import GridPose
from amslam_sim.alfred.rects import Rect
from amslam_sim.world.geometry import GRID_M, heading

ALFRED_EYE_M = 1.576
SIZE_PX = 300
FOCAL_PX = (SIZE_PX / 2) / math.tan(math.radians(30.0))
BORDER_PX = 2
MIN_VIEWS = 3


def cast(pose: GridPose, u: float, v: float, plane_z: float) -> tuple[float, float] | None:
    """World (x, y) where pixel (u, v) of the expert's frame meets the plane z = plane_z."""
    a = (u - (SIZE_PX - 1) / 2) / FOCAL_PX
    b = (v - (SIZE_PX - 1) / 2) / FOCAL_PX
    h = math.radians(pose.horizon_deg)
    fwd = math.cos(h) - b * math.sin(h)
    dz = -math.sin(h) - b * math.cos(h)
    if dz >= -1e-6:
        return None
    t = (plane_z - ALFRED_EYE_M) / dz
    if t <= 0:
        return None
    di, dj = heading(pose.rotation_deg)
    ri, rj = heading((pose.rotation_deg + 90) % 360)
    x = pose.i * GRID_M + t * (fwd * di + a * ri)
    y = pose.j * GRID_M + t * (fwd * dj + a * rj)
    return x, y


def rim_footprint(views: list[tuple[GridPose, tuple[int, int, int, int]]],
                  plane_z: float) -> Rect | None:
    """The footprint (x0, y0, x1, y1) the views agree on, None with fewer than MIN_VIEWS."""
    edges: dict[str, list[float]] = {'x0': [], 'x1': [], 'y0': [], 'y1': []}
    for pose, (u0, v0, u1, v1) in views:
        di, dj = heading(pose.rotation_deg)
        ri, rj = heading((pose.rotation_deg + 90) % 360)
        vc = (v0 + v1) / 2
        uc = (u0 + u1) / 2
        probes: list[tuple[tuple[float, float], tuple[int, int]]] = []
        if v1 < SIZE_PX - BORDER_PX:
            probes.append(((uc, v1), (-di, -dj)))   # near rim
        if v0 > BORDER_PX:
            probes.append(((uc, v0), (di, dj)))     # far rim
        if u0 > BORDER_PX:
            probes.append(((u0, vc), (-ri, -rj)))   # left side
        if u1 < SIZE_PX - BORDER_PX:
            probes.append(((u1, vc), (ri, rj)))     # right side
        for (u, v), (ex, ey) in probes:
            p = cast(pose, u, v, plane_z)
            if p is None:
                continue
            if ex:
                edges['x1' if ex > 0 else 'x0'].append(p[0])
            else:
                edges['y1' if ey > 0 else 'y0'].append(p[1])
    if any(len(v) < MIN_VIEWS for v in edges.values()):
        return None
    x0, x1 = statistics.median(edges['x0']), statistics.median(edges['x1'])
    y0, y1 = statistics.median(edges['y0']), statistics.median(edges['y1'])
    if x1 - x0 < 0.1 or y1 - y0 < 0.1:
        return None
    return x0, y0, x1, y1
