"""Fit a replica of one ALFRED floor plan: free cells, fixed objects' footprints and heights, walls.

Rules (docs/alfred_replica.md):

- **Free cells**: the layout file's cells, the start cells and every cell the experts walk
  through (:class:`~amslam_sim.alfred_evidence.FloorPlanEvidence`). Nothing else is navigable.
- **Facing**: a fixed object's front faces the agent that interacts with it (the most common
  expert rotation at its interactions, turned 180 degrees).
- **Contents**: every movable object's start position in every trajectory of the floor plan is
  assigned to the fixed receptacle that holds it (labelled by the experts' pickups where known,
  else the nearest receptacle whose height window fits, see :mod:`amslam_sim.alfred_templates`).
- **Footprints**: the class's typical size around the objectId's position, grown to hold the
  receptacle's contents, then cut back until it covers no free cell. Counter tops are unions of
  the blocked cells their contents lie in. Drawers and cabinets built into furniture (a counter,
  a dresser) stand with their fronts 1 cm proud of the furniture's front.
- **Heights**: from the objectId's height and the class's vertical rule, or, for furniture
  standing on the floor, from the heights of its contents.
- **Walls**: blocked cells outside every footprint, connected to the border of the room box, are
  filled with wall up to the ceiling.
"""

from __future__ import annotations

import statistics
from collections import Counter, deque
from collections.abc import Iterable
from dataclasses import dataclass, field

from amslam_sim.alfred_coords import GridPose
from amslam_sim.alfred_evidence import FixedEvidence, FloorPlanEvidence
from amslam_sim.alfred_rects import (
    Rect,
    cell_rect,
    cells_under,
    clip_to_blocked,
    cover,
    distance,
    front_edge,
    grow,
    intersect,
    oriented,
    overlap,
    subtract_all,
    tile_cells,
)
from amslam_sim.alfred_templates import EMBEDDED, HOSTS, TEMPLATES, template
from amslam_sim.alfred_views import rim_footprint
from amslam_sim.geometry import GRID_M, heading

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


# ---------------------------------------------------------------------------------------------
# Facing and content assignment


def free_distance(anchor: Vec3, facing_deg: int, free: frozenset[Cell]) -> float:
    """Metres from the anchor, straight ahead along a direction, to the nearest free cell whose
    centre lies within FREE_BAND_M of that line and within 45 degrees of it (distance ahead plus
    distance aside; inf: none within FREE_SEARCH_M)."""
    di, dj = heading(facing_deg)
    ci, cj = _cell(anchor[0], anchor[1])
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


# ---------------------------------------------------------------------------------------------
# The fit


def fit(ev: FloorPlanEvidence) -> FloorPlanModel:
    free = frozenset(ev.free)
    specs = {oid: _initial(ev, f, free) for oid, f in ev.fixed.items()}
    receptacles = [s for s in specs.values() if template(s.object_type).window != (0.0, 0.0)]
    for f in ev.fixed.values():
        specs[f.object_id].contents.extend(f.contents)
    labelled = {(t, p) for f in ev.fixed.values() for t, p in f.contents}
    for type_name, pos in ev.samples:
        if (type_name, pos) in labelled:
            continue
        best = best_receptacle(receptacles, *pos, free)
        if best is not None:
            best.contents.append((type_name, pos))
    for spec in specs.values():
        _footprint(spec, free)
    _levels(specs)
    _counter_regions(specs, free)
    _embed(specs, free)
    _separate_openables(specs)
    _below_basins(specs)
    _separate(specs)
    walls, bounds = _walls(ev, free, specs)
    top = round(max([s.top for s in specs.values()] + [2.5]) + 0.2, 2)
    from amslam_sim.alfred_carve import carve

    _cuts, walls = carve(specs, walls, top, ev.sightlines)
    return FloorPlanModel(ev.name, room_type(ev.name), ev.floor, free, specs, bounds, walls, top)


def _initial(ev: FloorPlanEvidence, f: FixedEvidence, free: frozenset[Cell]) -> FixedSpec:
    anchor = ev.anchor(f.object_id)
    facing = facing_of(f, anchor, free)
    t = template(f.object_type)
    cx, cy = anchor[0], anchor[1]
    if t.at_front:
        di, dj = heading(facing)
        back = t.depth / 2 - PROUD_M
        cx, cy = cx - di * back, cy - dj * back
    rect = oriented(cx, cy, t.width, t.depth, facing)
    spec = FixedSpec(f.object_id, f.object_type, anchor, facing, [rect], 0.0, t.height,
                     t.level if not t.relative else anchor[2] + t.level)
    spec.poses = [p for p, _a in f.poses]
    spec.views = list(f.views)
    return spec


OPEN_AT_START: tuple[str, ...] = ('Box',)  # experts put things into boxes without opening them


def _footprint(spec: FixedSpec, free: frozenset[Cell]) -> None:
    """Grow to the contents, cut away free cells."""
    ax, ay, _ = spec.anchor
    if spec.object_type == 'CounterTop':
        return
    rect = spec.rects[0]
    t = template(spec.object_type)
    for _type, (x, y, _z) in spec.contents:
        if distance(rect, x, y) <= max(t.reach_m, 0.05):
            rect = cover(rect, x, y, 0.04)
    clipped = clip_to_blocked(rect, free, (ax, ay), CLEARANCE_M)
    if clipped is None:
        half = MIN_SIZE_M / 2
        clipped = (ax - half, ay - half, ax + half, ay + half)
    spec.rects = [clipped]


SUPPORTED: tuple[str, ...] = ('SinkBasin', 'StoveBurner', 'Faucet', 'Microwave',
                              'CoffeeMachine', 'Toaster')


def _cell(x: float, y: float) -> Cell:
    return round(x / GRID_M), round(y / GRID_M)


def _centre(r: Rect) -> tuple[float, float]:
    return (r[0] + r[2]) / 2, (r[1] + r[3]) / 2


def _near(cell: Cell, cells: set[Cell], reach: int) -> bool:
    return any((cell[0] + di, cell[1] + dj) in cells
               for di in range(-reach, reach + 1) for dj in range(-reach, reach + 1))


def _counter_regions(specs: dict[str, FixedSpec], free: frozenset[Cell]) -> None:
    """Counter tops: the blocked cells of their contents and position, of what stands on or in
    them (sinks, burners, appliances at counter height) and of the cabinets and drawers under
    them, gaps of up to two cells closed."""
    counters = [s for s in specs.values() if s.object_type == 'CounterTop']
    regions: dict[str, set[Cell]] = {}
    for c in counters:
        cells = {_cell(x, y) for _t, (x, y, _z) in c.contents}
        cells.add(_cell(c.anchor[0], c.anchor[1]))
        regions[c.object_id] = {cell for cell in cells if cell not in free}
    for spec in specs.values():
        t = spec.object_type
        if t in SUPPORTED:
            top = spec.anchor[2] + (0.02 if t == 'SinkBasin' else 0.0)
            fits = [c for c in counters if -0.12 <= top - c.level <= 0.1]
        elif t in EMBEDDED:
            fits = [c for c in counters if spec.top <= c.level + 0.05]
        else:
            continue
        cell = _cell(spec.anchor[0], spec.anchor[1])
        near = [c for c in fits if _near(cell, regions[c.object_id], 2 if t in SUPPORTED else 1)]
        if not near:
            continue
        best = min(near, key=lambda c: (c.anchor[0] - spec.anchor[0]) ** 2
                   + (c.anchor[1] - spec.anchor[1]) ** 2)
        regions[best.object_id].update(cl for cl in cells_under(spec.rect) if cl not in free)
    for c in counters:
        tiles = _tile_region(regions[c.object_id], free) or [cell_rect(*_cell(*c.anchor[:2]))]
        clipped = [clip_to_blocked(t, free, _centre(t), CLEARANCE_M) for t in tiles]
        c.rects = [t for t in clipped if t is not None] or tiles


def _tile_region(cells: set[Cell], free: frozenset[Cell]) -> list[Rect]:
    """Close gaps of up to two blocked cells along rows and columns, then tile."""
    cells = set(cells)
    for _ in range(2):
        added = set()
        for i, j in cells:
            for di, dj in ((1, 0), (0, 1)):
                for gap in (2, 3):
                    if (i + di * gap, j + dj * gap) in cells:
                        between = [(i + di * k, j + dj * k) for k in range(1, gap)]
                        if not any(b in free for b in between):
                            added.update(between)
        cells |= added
    return tile_cells(cells)


def _median_level(spec: FixedSpec) -> float | None:
    zs = [z for _t, (_x, _y, z) in spec.contents if fits_height(spec, z)]
    return round(statistics.median(zs), 3) if zs else None


def _levels(specs: dict[str, FixedSpec]) -> None:
    """Vertical extent of every fixed object (see the module docstring)."""
    for spec in specs.values():
        t, az = template(spec.object_type), spec.anchor[2]
        kind = spec.object_type
        if t.floor_standing and kind not in ('Fridge', 'GarbageCan', 'LaundryHamper',
                                             'FloorLamp', 'BathtubBasin'):
            level = _median_level(spec) or t.level
            if kind == 'Cart':
                level = max(level, 0.6)
            spec.level = level
            spec.z0, spec.height = 0.0, max(level, 0.2)
            if kind in ('ArmChair', 'Sofa', 'Bed'):
                spec.height = max(t.height, level + 0.3)
        elif kind == 'Fridge':
            top = max([z for _t, (_x, _y, z) in spec.contents] + [0.0])
            spec.z0, spec.height, spec.level = 0.0, max(t.height, top + 0.3), 0.12
        elif kind == 'BathtubBasin':
            level = _median_level(spec)
            spec.z0, spec.height = 0.0, max(0.3, az + 0.12)
            spec.level = min(max(0.05, level if level is not None else az - 0.2), spec.height - 0.1)
        elif t.floor_standing:
            spec.z0, spec.height, spec.level = 0.0, t.height, t.level
        elif kind in ('CounterTop', 'Shelf'):
            spec.level = az
            spec.z0 = 0.0 if kind == 'CounterTop' else max(0.0, az - t.height)
            spec.height = az - spec.z0
        elif kind == 'StoveBurner':
            spec.z0, spec.height, spec.level = max(0.0, az - 0.02), t.height, az
        elif kind == 'Cabinet':
            spec.z0 = max(0.0, az - 0.42)
            spec.height = az + 0.42 - spec.z0
            spec.level = max(spec.z0 + 0.02, az - 0.35)
        elif kind == 'Drawer':
            spec.z0 = max(0.0, az + t.level - 0.015)
            spec.height, spec.level = t.height, spec.z0 + 0.015
        elif kind == 'SinkBasin':  # bottom: where its contents lie, else below the anchor
            zs = sorted(z for _t, (_x, _y, z) in spec.contents if fits_height(spec, z))
            spec.level = zs[len(zs) // 4] if zs else max(0.02, az + t.level)
            spec.z0 = spec.level - 0.02
            spec.height = max(az + 0.02, spec.level + 0.08) - spec.z0
        elif kind == 'Faucet':  # from below its anchor down to the counter (see _embed)
            spec.z0, spec.height, spec.level = max(0.0, az - 0.2), 0.25, az
        elif kind in ('HandTowelHolder', 'TowelHolder', 'ToiletPaperHanger'):
            spec.z0, spec.height, spec.level = max(0.0, az - 0.02), t.height, az + 0.02
        else:
            spec.z0, spec.height, spec.level = max(0.0, az), t.height, az + t.level
    _stack_drawers(specs)


def _stack_drawers(specs: dict[str, FixedSpec]) -> None:
    """Drawers of one chest: each ends below the one above it."""
    drawers = [s for s in specs.values() if s.object_type == 'Drawer']
    for d in drawers:
        above = [o.z0 for o in drawers if o is not d and o.z0 > d.z0 + 0.02
                 and overlap(o.rect, d.rect, 0.02)]
        if above:
            d.height = max(0.06, min(d.height, min(above) - d.z0 - 0.01))


def _host_of(spec: FixedSpec, specs: dict[str, FixedSpec]) -> FixedSpec | None:
    """The furniture a drawer or cabinet is built into (its top above the drawer's top)."""
    ax, ay, _ = spec.anchor
    best: tuple[float, str, FixedSpec] | None = None
    for h in specs.values():
        if h.object_type not in HOSTS or h.object_type == 'Shelf':
            continue
        if h.level < spec.z0 + 0.1 or spec.z0 > h.level:
            continue
        d = min(distance(r, ax, ay) for r in h.rects)
        if d <= 0.15 and (best is None or d < best[0]):
            best = (d, h.object_id, h)
    return best[2] if best else None


def _embed(specs: dict[str, FixedSpec], free: frozenset[Cell]) -> None:
    """Drawers and cabinets into their furniture; sinks, burners and appliances onto it."""
    for spec in specs.values():
        if spec.object_type == 'Shelf':
            host = _host_of(spec, specs)
            if host is not None and host.object_type != 'CounterTop':
                spec.host = host.object_id
                host.hosted.append(spec.object_id)
        elif spec.object_type in EMBEDDED:
            host = _host_of(spec, specs)
            if host is None:
                continue
            spec.host = host.object_id
            host.hosted.append(spec.object_id)
            spec.height = min(spec.height, host.level - TOP_SLAB_M - 0.005 - spec.z0)
            spec.height = max(spec.height, 0.06)
            spec.level = min(spec.level, spec.z0 + spec.height - 0.03)
            spec.rects = [_proud(spec, host, free)]
        elif spec.object_type in ('SinkBasin', 'StoveBurner', 'Faucet', 'Microwave',
                                  'CoffeeMachine', 'Toaster'):
            host = _support(spec, specs)
            if host is None:
                continue
            spec.host = host.object_id
            if spec.object_type == 'SinkBasin':
                front = _to_front(spec, host)
                seen = _seen_rim(spec, host.level, free)
                spec.rects = [front if seen is None else _hull(front, seen, spec, free)]
                for counter in specs.values():
                    if counter.object_type in HOSTS and any(
                            intersect(r, spec.rect) for r in counter.rects):
                        counter.holes.append(spec.rect)
                spec.height = max(spec.height, host.level - spec.z0)
            elif spec.object_type == 'StoveBurner':
                spec.z0 = max(spec.z0, host.level)
                spec.level = spec.z0 + spec.height
            elif spec.object_type == 'Faucet':
                top = spec.top
                spec.z0 = min(spec.z0, host.level)
                spec.height = top - spec.z0


def _seen_rim(spec: FixedSpec, rim_z: float, free: frozenset[Cell]) -> Rect | None:
    """A basin's opening where the experts' views put it (:mod:`amslam_sim.alfred_views`),
    grown by its rim, kept off the free cells."""
    seen = rim_footprint(spec.views, rim_z)
    if seen is None:
        return None
    centre = ((seen[0] + seen[2]) / 2, (seen[1] + seen[3]) / 2)
    return clip_to_blocked(grow(seen, BASIN_WALL_M), free, centre, CLEARANCE_M)


def _hull(a: Rect, b: Rect, spec: FixedSpec, free: frozenset[Cell]) -> Rect:
    hull = (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))
    return clip_to_blocked(hull, free, (spec.anchor[0], spec.anchor[1]), CLEARANCE_M) or a


def _to_front(spec: FixedSpec, host: FixedSpec) -> Rect:
    """A basin's footprint reaching forward to BASIN_RIM_M behind its counter's front."""
    r = spec.rect
    ax, ay, _ = spec.anchor
    edge = front_edge(min(host.rects, key=lambda h: distance(h, ax, ay)), spec.facing_deg)
    f = spec.facing_deg % 360
    if f == 0 and edge - BASIN_RIM_M > r[3]:
        return r[0], r[1], r[2], edge - BASIN_RIM_M
    if f == 180 and edge + BASIN_RIM_M < r[1]:
        return r[0], edge + BASIN_RIM_M, r[2], r[3]
    if f == 90 and edge - BASIN_RIM_M > r[2]:
        return r[0], r[1], edge - BASIN_RIM_M, r[3]
    if f == 270 and edge + BASIN_RIM_M < r[0]:
        return edge + BASIN_RIM_M, r[1], r[2], r[3]
    return r


def _support(spec: FixedSpec, specs: dict[str, FixedSpec]) -> FixedSpec | None:
    """The counter (or other furniture) something stands on or in."""
    ax, ay, az = spec.anchor
    margin = 0.3 if spec.object_type == 'Faucet' else 0.05
    best: tuple[float, str, FixedSpec] | None = None
    for h in specs.values():
        if h.object_type not in HOSTS or not -0.05 < az - h.level + 0.2 < 0.5:
            continue
        d = min(distance(r, ax, ay) for r in h.rects)
        if d <= margin and (best is None or (d, h.object_id) < best[:2]):
            best = (d, h.object_id, h)
    return best[2] if best else None


def host_facing(spec: FixedSpec, host_rect: Rect, free: frozenset[Cell]) -> int:
    """The side of the host's footprint that faces free floor, nearest the anchor (the
    current facing when no side does)."""
    ax, ay, _ = spec.anchor
    best: tuple[float, int] | None = None
    for f in (0, 90, 180, 270):
        di, dj = heading(f)
        edge = front_edge(host_rect, f)
        to_side = abs(edge - (ax if di else ay))
        for k in range(1, 4):
            x = (edge + di * 0.15 * k) if di else ax
            y = (edge + dj * 0.15 * k) if dj else ay
            if any(_cell(x + dj * w, y - di * w) in free for w in (-0.2, 0.0, 0.2)):
                if best is None or (to_side, f) < best:
                    best = (to_side, f)
                break
    return best[1] if best else spec.facing_deg


def _proud(spec: FixedSpec, host: FixedSpec, free: frozenset[Cell]) -> Rect:
    """Footprint of a drawer / cabinet whose front is 1 cm in front of its host's front (the
    side of the host facing free floor), its width the class's, grown to its contents."""
    ax, ay, _ = spec.anchor
    rect = min(host.rects, key=lambda r: distance(r, ax, ay))
    f = spec.facing_deg = host_facing(spec, rect, free)
    t = template(spec.object_type)
    front = front_edge(rect, f) + PROUD_M * (1 if f in (0, 90) else -1)
    di, dj = heading(f)
    back = front - t.depth * (di + dj)
    centre = ay if di else ax
    lo, hi = centre - t.width / 2, centre + t.width / 2
    for _type, (x, y, _z) in spec.contents:
        v = y if di else x
        if abs(v - centre) <= t.width / 2 + t.reach_m:
            lo, hi = min(lo, v - 0.04), max(hi, v + 0.04)
    if f % 180 == 0:
        out = (lo, min(front, back), hi, max(front, back))
    else:
        out = (min(front, back), lo, max(front, back), hi)
    clipped = clip_to_blocked(out, free, (ax, ay), CLEARANCE_M - 2 * PROUD_M)
    return clipped if clipped is not None else spec.rect


OPENABLE_FIXED: tuple[str, ...] = ('Cabinet', 'Drawer', 'Fridge', 'Microwave', 'Safe')


def _z_overlap(a: FixedSpec, b: FixedSpec) -> bool:
    return min(a.top, b.top) - max(a.z0, b.z0) > 0.02


def _separate_openables(specs: dict[str, FixedSpec]) -> None:
    """Cabinets, drawers and appliances that open do not overlap each other (what is inside one
    would be hidden in the other): one above the other ends below it; side by side, the pair
    is cut between their positions (across their fronts when they face the same way)."""
    doors = [s for s in specs.values() if s.object_type in OPENABLE_FIXED]
    for k, a in enumerate(doors):
        for b in doors[k + 1:]:
            if not _z_overlap(a, b) or intersect(a.rect, b.rect) is None:
                continue
            low, high = sorted((a, b), key=lambda s: (s.z0 + s.top, s.object_id))
            if (high.z0 + high.top) - (low.z0 + low.top) > 0.3 and high.z0 - low.z0 > 0.1:
                low.height = high.z0 - 0.005 - low.z0
                low.level = min(low.level, low.top - 0.03)
                continue
            same = a.facing_deg % 180 == b.facing_deg % 180
            a.rects[0], b.rects[0] = _split(a, b, (1 if a.facing_deg % 180 == 0 else 0)
                                            if same else None)


def _below_basins(specs: dict[str, FixedSpec]) -> None:
    """What stands under a sink basin ends below the basin."""
    basins = [s for s in specs.values() if s.object_type == 'SinkBasin']
    for spec in specs.values():
        if spec.object_type not in EMBEDDED:
            continue
        for basin in basins:
            if intersect(spec.rect, basin.rect) is not None and spec.top > basin.z0 - 0.005 \
                    and spec.z0 < basin.z0:
                spec.height = max(0.06, basin.z0 - 0.005 - spec.z0)
                spec.level = min(spec.level, spec.top - 0.03)


def _separate(specs: dict[str, FixedSpec]) -> None:
    """Floor-standing objects do not overlap: counters give way, then the later of a pair."""
    standing = [s for s in specs.values()
                if template(s.object_type).floor_standing and s.host is None]
    for counter in (s for s in specs.values() if s.object_type == 'CounterTop'):
        holes = [s.rect for s in standing]
        holes += [s.rect for s in specs.values()
                  if s.object_type in EMBEDDED and s.host is None and s.z0 < counter.level - 0.1]
        pieces = subtract_all(counter.rects, holes)
        counter.rects = [p for p in pieces if p[2] - p[0] > 0.05 and p[3] - p[1] > 0.05] or \
            counter.rects
    for a_index, a in enumerate(standing):
        for b in standing[a_index + 1:]:
            if intersect(a.rect, b.rect) is not None:
                a.rects[0], b.rects[0] = _split(a, b)


def _split(a: FixedSpec, b: FixedSpec, keep_axis: int | None = None) -> tuple[Rect, Rect]:
    """Both footprints cut back to the middle of their overlap, along the axis that loses the
    least (never along ``keep_axis``)."""
    ra, rb = a.rect, b.rect
    options = []
    for axis in (0, 1):
        if axis == keep_axis:
            continue
        ca, cb = a.anchor[axis], b.anchor[axis]
        lo = max(ra[axis], rb[axis])
        hi = min(ra[axis + 2], rb[axis + 2])
        cut = (lo + hi) / 2
        if ca <= cb:
            na = _with(ra, axis + 2, min(ra[axis + 2], cut))
            nb = _with(rb, axis, max(rb[axis], cut))
        else:
            na = _with(ra, axis, max(ra[axis], cut))
            nb = _with(rb, axis + 2, min(rb[axis + 2], cut))
        loss = (hi - lo) * (ra[3 - axis] - ra[1 - axis] + rb[3 - axis] - rb[1 - axis])
        options.append((loss, na, nb))
    _loss, na, nb = min(options)
    return na, nb


def _with(r: Rect, k: int, v: float) -> Rect:
    out = list(r)
    out[k] = v
    return out[0], out[1], out[2], out[3]


# ---------------------------------------------------------------------------------------------
# Walls


def _interior(cells: set[Cell]) -> set[Cell]:
    """What lies inside the room: the cells, one cell around them, and gaps of up to
    WALL_GAP_CELLS cells between them along a row or a column."""
    out = set(cells)
    for i, j in cells:
        out.update((i + di, j + dj) for di in (-1, 0, 1) for dj in (-1, 0, 1))
    closed = set(out)
    for i, j in out:
        for di, dj in ((1, 0), (0, 1)):
            for gap in range(2, WALL_GAP_CELLS + 2):
                if (i + di * gap, j + dj * gap) in out:
                    closed.update((i + di * k, j + dj * k) for k in range(1, gap))
                    break
    return closed


def _walls(ev: FloorPlanEvidence, free: frozenset[Cell],
           specs: dict[str, FixedSpec]) -> tuple[list[Rect], Rect]:
    """Wall rectangles (blocked cells outside everything, reaching the border) and the room box."""
    taken: set[Cell] = set()
    for spec in specs.values():
        for r in spec.rects:
            taken.update(cells_under(r))
    for _t, (x, y, _z) in ev.samples:
        taken.add((round(x / GRID_M), round(y / GRID_M)))
    known = _interior(set(free) | taken)
    i0 = min(c[0] for c in known) - 1
    i1 = max(c[0] for c in known) + 1
    j0 = min(c[1] for c in known) - 1
    j1 = max(c[1] for c in known) + 1
    outside: set[Cell] = set()
    todo = deque((i, j) for i in range(i0, i1 + 1) for j in range(j0, j1 + 1)
                 if i in (i0, i1) or j in (j0, j1))
    while todo:
        c = todo.popleft()
        if c in outside or c in known or not (i0 <= c[0] <= i1 and j0 <= c[1] <= j1):
            continue
        outside.add(c)
        i, j = c
        todo.extend(((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)))
    inner = {c for c in outside if i0 < c[0] < i1 and j0 < c[1] < j1}
    lo, hi = cell_rect(i0 + 1, j0 + 1), cell_rect(i1 - 1, j1 - 1)
    return tile_cells(inner), (lo[0], lo[1], hi[2], hi[3])


def spec_names() -> list[str]:
    return sorted(TEMPLATES)
