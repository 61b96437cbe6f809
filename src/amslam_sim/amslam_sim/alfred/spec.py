"""The fitted replica of an ALFRED floor plan as data, and the rules the fit's steps share.

:class:`FixedSpec` (a fixed object: footprint, heights, facing, contents) and
:class:`FloorPlanModel` (the floor plan); which way a fixed object faces (:func:`facing_of`) and
which receptacle a position belongs to (:func:`best_receptacle`, :func:`parent_spec`). Metres,
world frame (x east, y north, z up from the floor). The fit itself: :mod:`amslam_sim.alfred.fit`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field

from amslam_sim.alfred.coords import GridPose
from amslam_sim.alfred.evidence import FixedEvidence
from amslam_sim.alfred.rects import Rect, distance
from amslam_sim.alfred.templates import EMBEDDED, template
from amslam_sim.world.geometry import GRID_M, heading

Vec3 = tuple[float, float, float]
Cell = tuple[int, int]
PROUD_M = 0.01
# How close furniture comes to the centre of a free cell (L-infinity, metres): what lies on
# ALFRED's furniture is at least 0.29 m from every free cell's centre (99.5 % of 111,079 start
# positions), cabinet fronts at least 0.21 m (99 %): AI2-THOR's agent keeps about 0.2 m away.
CLEARANCE_M = 0.2
BASIN_RIM_M = 0.06
BASIN_WALL_M = 0.03
TOP_SLAB_M = 0.04
COUNTER_RANGE_M = 3.0
MIN_SIZE_M = 0.06
WALL_GAP_CELLS = 4
FREE_SEARCH_M = 2.0
FREE_BAND_M = 0.3
VOTE_WEIGHT_M = 1.0
SIDE_VOTE_WEIGHT_M = 0.1  # experts open drawers and cabinets from beside them


@dataclass
class FixedSpec:
    """A fixed object of the replica: where and how big, before it is built into boxes."""

    object_id: str
    object_type: str
    anchor: Vec3
    facing_deg: int
    rects: list[Rect]
    z0: float
    height: float
    level: float  # height of the surface its contents stand on (metres above the floor)
    host: str | None = None
    hosted: list[str] = field(default_factory=list)
    holes: list[Rect] = field(default_factory=list)
    contents: list[tuple[str, Vec3]] = field(default_factory=list)
    poses: list[GridPose] = field(default_factory=list)  # where experts interact with it
    views: list[tuple[GridPose, tuple[int, int, int, int]]] = field(default_factory=list)

    def viewer_right_m(self) -> float:
        """Mean offset of the experts' positions to the right of a viewer facing its front."""
        if not self.poses:
            return 0.0
        ri, rj = heading((self.facing_deg + 270) % 360)
        return sum((p.i * GRID_M - self.anchor[0]) * ri + (p.j * GRID_M - self.anchor[1]) * rj
                   for p in self.poses) / len(self.poses)

    @property
    def rect(self) -> Rect:
        """Bounding rectangle of the footprint."""
        return (min(r[0] for r in self.rects), min(r[1] for r in self.rects),
                max(r[2] for r in self.rects), max(r[3] for r in self.rects))

    @property
    def top(self) -> float:
        return self.z0 + self.height


@dataclass
class FloorPlanModel:
    """Everything about a floor plan that does not change between its trajectories."""

    name: str
    room_type: str
    floor: float
    free: frozenset[Cell]
    specs: dict[str, FixedSpec]
    bounds: Rect
    walls: list[Rect]
    ceiling_m: float


def room_type(floor_plan: str) -> str:
    n = int(''.join(ch for ch in floor_plan if ch.isdigit()))
    return {0: 'kitchen', 2: 'living_room', 3: 'bedroom', 4: 'bathroom'}.get(n // 100, 'kitchen')


def cell_of(x: float, y: float) -> Cell:
    return round(x / GRID_M), round(y / GRID_M)


def free_distance(anchor: Vec3, facing_deg: int, free: frozenset[Cell]) -> float:
    """Metres from the anchor, straight ahead along a direction, to the nearest free cell whose
    centre lies within FREE_BAND_M of that line and within 45 degrees of it (distance ahead plus
    distance aside; inf: none within FREE_SEARCH_M)."""
    di, dj = heading(facing_deg)
    ci, cj = cell_of(anchor[0], anchor[1])
    reach = int(FREE_SEARCH_M / GRID_M) + 1
    best = float('inf')
    for i in range(ci - reach, ci + reach + 1):
        for j in range(cj - reach, cj + reach + 1):
            if (i, j) not in free:
                continue
            dx, dy = i * GRID_M - anchor[0], j * GRID_M - anchor[1]
            fwd, lat = dx * di + dy * dj, dx * dj - dy * di
            if abs(lat) <= min(fwd, FREE_BAND_M) and fwd <= FREE_SEARCH_M:
                best = min(best, fwd + abs(lat))
    return best


def _side(anchor: Vec3, pose: GridPose) -> int:
    """The side of the object an agent stands on (the dominant axis of anchor -> agent)."""
    dx, dy = pose.i * GRID_M - anchor[0], pose.j * GRID_M - anchor[1]
    if abs(dx) > abs(dy):
        return 90 if dx > 0 else 270
    return 0 if dy > 0 else 180


def facing_of(ev: FixedEvidence, anchor: Vec3, free: frozenset[Cell]) -> int:
    """Front direction. Drawers and cabinets, which experts open from beside them: towards the
    free floor nearest straight ahead. Everything else: the side most expert interactions stand
    on (the free floor nearest straight ahead breaks ties and decides when there are none)."""
    votes: Counter[int] = Counter()
    poses = [p for p, _a in ev.poses] + ([ev.openable_pose] if ev.openable_pose else [])
    for pose in poses:
        votes[_side(anchor, pose)] += 1
    total = max(sum(votes.values()), 1)
    weight = SIDE_VOTE_WEIGHT_M if ev.object_type in EMBEDDED else VOTE_WEIGHT_M

    def score(r: int) -> tuple[float, float, int]:
        ahead = min(free_distance(anchor, r, free), FREE_SEARCH_M + 0.5)
        return ahead - weight * votes[r] / total, -votes[r], r

    return min((0, 90, 180, 270), key=score)


def _relative(spec: FixedSpec, z: float) -> float:
    t = template(spec.object_type)
    return z - spec.anchor[2] if t.relative else z


def fits_height(spec: FixedSpec, z: float) -> bool:
    t = template(spec.object_type)
    lo, hi = t.window
    return t.window != (0.0, 0.0) and lo <= _relative(spec, z) <= hi


def _score(spec: FixedSpec, x: float, y: float, z: float, free: frozenset[Cell]) -> float | None:
    """How well a position fits a receptacle (lower is better), None when it cannot be in it."""
    if not fits_height(spec, z):
        return None
    t = template(spec.object_type)
    vertical = abs(_relative(spec, z) - t.level)
    if spec.object_type == 'CounterTop':
        d = ((x - spec.anchor[0]) ** 2 + (y - spec.anchor[1]) ** 2) ** 0.5
        if d > COUNTER_RANGE_M or (round(x / GRID_M), round(y / GRID_M)) in free:
            return None
        return 0.3 + 0.1 * d + vertical
    d = distance(spec.rect, x, y)
    return None if d > t.reach_m else d + vertical


def best_receptacle(specs: list[FixedSpec], x: float, y: float, z: float,
                    free: frozenset[Cell]) -> FixedSpec | None:
    scored = [(s, _score(s, x, y, z, free)) for s in specs]
    ok = [(v, s.object_id, s) for s, v in scored if v is not None]
    return min(ok)[2] if ok else None


def parent_spec(specs: Iterable[FixedSpec], x: float, y: float, z: float) -> FixedSpec | None:
    """The fitted receptacle an object at (x, y, z) lies in or on: its height fits, it is within
    the class's reach of the footprint, best by horizontal distance plus height off its level."""
    best: tuple[float, str, FixedSpec] | None = None
    for spec in specs:
        if template(spec.object_type).window == (0.0, 0.0) or not fits_height(spec, z):
            continue
        d = min(distance(r, x, y) for r in spec.rects)
        if d > max(0.1, template(spec.object_type).reach_m):
            continue
        score = d + abs(z - spec.level)
        if best is None or (score, spec.object_id) < best[:2]:
            best = (score, spec.object_id, spec)
    return best[2] if best else None


OPEN_AT_START: tuple[str, ...] = ('Box',)  # experts put things into boxes without opening them


OPENABLE_FIXED: tuple[str, ...] = ('Cabinet', 'Drawer', 'Fridge', 'Microwave', 'Safe')
