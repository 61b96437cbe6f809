"""Where a small object goes on or in a receptacle: a free spot on one of its surfaces.

Candidates lie on a 3 cm lattice over each surface; a spot is free when the object's footprint
(plus a 1 cm gap) overlaps no other content standing on that surface and the object fits under
the surface's clearance. Orientations tried, in order: as given, turned 90 degrees, upright
(longest side vertical: a knife in a mug), then overhanging with only the centre on the surface
(but inside the room).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from amslam_sim.world.geometry import Box, FurnitureFrame, Surface, Vec3
from amslam_sim.world.scene import Scene, SceneObject
from amslam_sim.world.shapes import build

LATTICE_M = 0.03
GAP_M = 0.01
_LEVEL_TOL_M = 0.03


@dataclass(frozen=True)
class Placement:
    """Centre (x, y) and base height z of the object, world metres, and its extents (sx, sy, sz)."""

    x: float
    y: float
    z: float
    size: Vec3

    @property
    def footprint(self) -> tuple[float, float, float, float]:
        sx, sy, _ = self.size
        return self.x - sx / 2, self.y - sy / 2, self.x + sx / 2, self.y + sy / 2


def orientations(size: Vec3, turn: bool = True, lie_down: bool = False,
                 ) -> list[tuple[Vec3, bool]]:
    """(size, must_fit_inside) options in the order they are tried. ``lie_down``: an object
    standing on end or edge (put upright before) may, last of all, lie flat again."""
    sx, sy, sz = size
    if not turn:
        return [((sx, sy, sz), True), ((sx, sy, sz), False)]
    out: list[tuple[Vec3, bool]] = [((sx, sy, sz), True), ((sy, sx, sz), True)]
    a, b, c = sorted(size)
    if c > sz + 1e-6:
        out += [((b, a, c), True), ((a, b, c), True)]
    out += [((sx, sy, sz), False), ((sy, sx, sz), False)]
    if lie_down and sz > 1.6 * a:
        out += [((c, b, a), True), ((b, c, a), True), ((c, b, a), False), ((b, c, a), False)]
    return out


def occupied(scene: Scene, receptacle: SceneObject, surface: Surface,
             ignore: str | None = None) -> list[Box]:
    """Footprints (bounding boxes) of contents standing on one surface."""
    out = []
    for child in scene.children(receptacle.object_id):
        if child.object_id == ignore or child.is_picked_up:
            continue
        bb = child.bbox
        if abs(bb.lo[2] - surface.z) <= _LEVEL_TOL_M or (bb.lo[2] <= surface.z <= bb.hi[2]):
            out.append(bb)
    return out


def _candidates(surface: Surface, size: Vec3, inside: bool, room: Box) -> np.ndarray:
    """[K, 2] candidate centres on the lattice (overhanging ones stay inside the room)."""
    sx, sy, _ = size
    mx, my = (sx / 2, sy / 2) if inside else (0.0, 0.0)
    x0, x1 = surface.x0 + mx, surface.x1 - mx
    y0, y1 = surface.y0 + my, surface.y1 - my
    if not inside:
        x0, x1 = max(x0, room.lo[0] + sx / 2 + GAP_M), min(x1, room.hi[0] - sx / 2 - GAP_M)
        y0, y1 = max(y0, room.lo[1] + sy / 2 + GAP_M), min(y1, room.hi[1] - sy / 2 - GAP_M)
    if x1 < x0 - 1e-9 or y1 < y0 - 1e-9:
        return np.zeros((0, 2))
    xs = _axis(x0, x1)
    ys = _axis(y0, y1)
    return np.stack(np.meshgrid(xs, ys, indexing='ij'), -1).reshape(-1, 2)


def _axis(lo: float, hi: float) -> np.ndarray:
    n = max(1, int((hi - lo) / LATTICE_M) + 1)
    if n == 1:
        return np.array([(lo + hi) / 2])
    return np.linspace(lo, hi, n)


def _free(cands: np.ndarray, size: Vec3, taken: list[Box]) -> np.ndarray:
    """bool [K]: candidate footprints clear of every taken footprint."""
    ok = np.ones(len(cands), dtype=bool)
    hx, hy = size[0] / 2 + GAP_M, size[1] / 2 + GAP_M
    for b in taken:
        ox = np.minimum(cands[:, 0] + hx, b.hi[0]) - np.maximum(cands[:, 0] - hx, b.lo[0])
        oy = np.minimum(cands[:, 1] + hy, b.hi[1]) - np.maximum(cands[:, 1] - hy, b.lo[1])
        ok &= ~((ox > 0) & (oy > 0))
    return ok


def _choose(cands: np.ndarray, prefer: tuple[float, float] | None,
            rng: np.random.Generator | None) -> np.ndarray:
    if rng is not None:
        return cands[int(rng.integers(len(cands)))]
    if prefer is None:
        prefer = tuple(cands.mean(axis=0))
    d = np.hypot(cands[:, 0] - prefer[0], cands[:, 1] - prefer[1])
    return cands[int(np.argmin(d))]


def find_placement(scene: Scene, receptacle: SceneObject, size: Vec3,
                   prefer: tuple[float, float] | None = None,
                   rng: np.random.Generator | None = None, turn: bool = True,
                   ignore: str | None = None, prefer_z: float | None = None,
                   max_z: float | None = None, lie_down: bool = False) -> Placement | None:
    """A free spot for an object of ``size`` on the receptacle, or None.

    With ``rng`` the surface and spot are random; otherwise the first surface with room (the one
    just below ``prefer_z`` first, when given) and the spot on it nearest ``prefer`` (world x, y),
    or nearest the surface centre. ``max_z`` skips higher surfaces. ``turn=False``
    keeps the orientation (objects holding others); ``lie_down`` (see :func:`orientations`).
    """
    surfaces = [s for s in receptacle.surfaces if max_z is None or s.z <= max_z]
    if rng is not None:
        surfaces = [surfaces[k] for k in rng.permutation(len(surfaces))]
    elif prefer_z is not None:
        surfaces.sort(key=lambda s: (s.z > prefer_z + 0.05, abs(s.z - prefer_z)))
    for osize, inside in orientations(size, turn, lie_down):
        for surface in surfaces:
            if osize[2] > surface.clearance:
                continue
            cands = _candidates(surface, osize, inside, scene.shell.bounds)
            cands = cands[_free(cands, osize, occupied(scene, receptacle, surface, ignore))]
            if len(cands):
                x, y = _choose(cands, prefer, rng)
                return Placement(float(x), float(y), surface.z + 0.001, osize)
    return None


def put(scene: Scene, obj: SceneObject, receptacle: SceneObject, spot: Placement) -> None:
    """Move ``obj`` (and what it holds) to ``spot`` on ``receptacle``; rebuilds its shape."""
    old = obj.closed_bbox
    frame = FurnitureFrame(*spot.footprint, facing_deg=0)
    built = build(obj.object_type, frame, spot.z, spot.size[2])
    old_base = (old.centre[0], old.centre[1], old.lo[2])
    delta = (spot.x - old_base[0], spot.y - old_base[1], spot.z - old_base[2])
    for child in scene.descendants(obj.object_id):
        child.translate(delta)
    obj.shape, obj.shape_open, obj.surfaces = built.shape, built.shape_open, built.surfaces
    obj.parent = receptacle.object_id
    scene.touch()
