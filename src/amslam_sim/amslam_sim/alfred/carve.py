"""Carve sight lines: what AI2-THOR showed an expert, no replica furniture may hide.

Each expert interaction with a movable object that still lies where its trajectory put it is a
sight line: from the camera at the expert's pose to that object (AI2-THOR let the expert touch it,
so nothing stood in between). A fixed object whose box (footprint times its height range) cuts a
sight line is cut back: the cheapest of four side cuts or of removing the strip the line crosses,
keeping the object's anchor in its footprint; wall cabinets may instead be raised above the
line. The receptacle the line ends in or on is left alone; walls give
way the same way.
"""

from __future__ import annotations

from collections.abc import Iterable

from amslam_sim.alfred.coords import GridPose
from amslam_sim.alfred.rects import Rect, area, contains, subtract
from amslam_sim.alfred.spec import FixedSpec, parent_spec
from amslam_sim.world.geometry import GRID_M

Vec3 = tuple[float, float, float]
EYE_HEIGHT_M = 1.5        # the project's camera (docs/conventions.md)
END_LIFT_M = 0.03         # aim at the object's middle, above the surface it rests on
END_SKIP = 0.06           # ignore the last 6 % of the line (the object and what it rests on)
MARGIN_M = 0.02
LIFT_ABOVE_M = 1.0        # wall cabinets hanging higher than this may be raised instead
# Built from all their rectangles (others from one: they are only cut from a side).
MULTI_RECT = ('CounterTop', 'Shelf')
MAX_LOSS = 0.6            # never cut away more than this fraction of a footprint at once


def eye(pose: GridPose) -> Vec3:
    return pose.i * GRID_M, pose.j * GRID_M, EYE_HEIGHT_M


def clip_segment(a: Vec3, b: Vec3, lo: Vec3, hi: Vec3) -> tuple[float, float] | None:
    """Parameters (t0, t1) in [0, 1] of the part of segment a-b inside the box, or None."""
    t0, t1 = 0.0, 1.0
    for k in range(3):
        d = b[k] - a[k]
        if abs(d) < 1e-12:
            if not lo[k] <= a[k] <= hi[k]:
                return None
            continue
        u0, u1 = (lo[k] - a[k]) / d, (hi[k] - a[k]) / d
        if u0 > u1:
            u0, u1 = u1, u0
        t0, t1 = max(t0, u0), min(t1, u1)
        if t0 >= t1:
            return None
    return t0, t1


def _point(a: Vec3, b: Vec3, t: float) -> Vec3:
    return a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t


def _options(r: Rect, x0: float, y0: float, x1: float, y1: float,
             pieces: bool = True) -> list[list[Rect]]:
    """Ways to clear the strip [x0, x1] x [y0, y1] from the rectangle (with ``pieces``, also
    removing just the strip, which leaves several rectangles)."""
    m = MARGIN_M
    out = [[(r[0], r[1], min(r[2], x0 - m), r[3])], [(max(r[0], x1 + m), r[1], r[2], r[3])],
           [(r[0], r[1], r[2], min(r[3], y0 - m))], [(r[0], max(r[1], y1 + m), r[2], r[3])]]
    if pieces:
        out.append(subtract(r, (x0 - m, y0 - m, x1 + m, y1 + m)))
    return [[p for p in opt if p[2] - p[0] > 0.03 and p[3] - p[1] > 0.03] for opt in out]


def carve_box(rects: list[Rect], z0: float, z1: float, a: Vec3, b: Vec3,
              keep: tuple[float, float] | None, lift: bool,
              pieces: bool = True) -> tuple[list[Rect], float] | None:
    """The footprint (and base height) with the sight line a-b cleared; None when it does not
    cut the line or no cut keeps ``keep`` inside without losing more than MAX_LOSS. With
    ``lift`` the object may instead be raised (its base above the line, half its height kept)."""
    end = _point(a, b, 1.0 - END_SKIP)
    changed, out = False, []
    base = z0
    for r in rects:
        hit = clip_segment(a, end, (r[0], r[1], z0), (r[2], r[3], z1))
        if hit is None:
            out.append(r)
            continue
        p, q = _point(a, end, hit[0]), _point(a, end, hit[1])
        x0, x1 = sorted((p[0], q[0]))
        y0, y1 = sorted((p[1], q[1]))
        best: list[Rect] | None = None
        for opt in _options(r, x0, y0, x1, y1, pieces):
            kept = sum(area(o) for o in opt)
            if kept < (1 - MAX_LOSS) * area(r):
                continue
            if keep is not None and contains(r, *keep) and not any(contains(o, *keep)
                                                                   for o in opt):
                continue
            if best is None or kept > sum(area(o) for o in best):
                best = opt
        raised = max(p[2], q[2]) + MARGIN_M
        if lift and (z1 - raised) >= 0.5 * (z1 - z0) and \
                (best is None or sum(area(o) for o in best) < 0.9 * area(r)):
            base = max(base, raised)
            out.append(r)
        elif best is None:
            return None
        else:
            out.extend(best)
        changed = True
    return (out, base) if changed else None


def carve(specs: dict[str, FixedSpec], walls: list[Rect], wall_height: float,
          sightlines: Iterable[tuple[GridPose, Vec3]]) -> tuple[int, list[Rect]]:
    """Cut fixed objects and walls back from every sight line; returns (cuts made, walls)."""
    cuts = 0
    walls = list(walls)
    for pose, target in sightlines:
        a = eye(pose)
        b = (target[0], target[1], target[2] + END_LIFT_M)
        parent = parent_spec(specs.values(), *target)
        for spec in specs.values():
            if spec is parent or spec.object_type == 'Faucet':
                continue
            keep = None if spec.object_type == 'Shelf' else (spec.anchor[0], spec.anchor[1])
            lift = spec.object_type == 'Cabinet' and spec.z0 > LIFT_ABOVE_M
            new = carve_box(spec.rects, spec.z0, spec.top, a, b, keep, lift,
                            spec.object_type in MULTI_RECT)
            if new is not None:
                top = spec.top
                spec.rects, spec.z0 = new
                spec.height = top - spec.z0
                cuts += 1
        new_walls = carve_box(walls, 0.0, wall_height, a, b, None, False)
        if new_walls is not None:
            walls = new_walls[0]
            cuts += 1
    return cuts, walls
