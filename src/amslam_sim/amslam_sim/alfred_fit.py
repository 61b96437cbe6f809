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
from dataclasses import dataclass, field

from amslam_sim.alfred_evidence import FixedEvidence, FloorPlanEvidence
from amslam_sim.alfred_rects import (
    Rect,
    cell_rect,
    cells_under,
    clip_to_blocked,
    contains,
    cover,
    distance,
    front_edge,
    intersect,
    oriented,
    overlap,
    subtract_all,
    tile_cells,
)
from amslam_sim.alfred_templates import EMBEDDED, HOSTS, TEMPLATES, template
from amslam_sim.geometry import GRID_M, heading

Vec3 = tuple[float, float, float]
Cell = tuple[int, int]
PROUD_M = 0.01
TOP_SLAB_M = 0.04
COUNTER_RANGE_M = 3.0
MIN_SIZE_M = 0.06
WALL_GAP_CELLS = 4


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


def facing_of(ev: FixedEvidence, anchor: Vec3, free: frozenset[Cell]) -> int:
    """Front direction: opposite to the experts' rotation when they interact with it."""
    votes: Counter[int] = Counter()
    if ev.openable_pose is not None:
        votes[(ev.openable_pose.rotation_deg + 180) % 360] += 2
    for pose, _action in ev.poses:
        votes[(pose.rotation_deg + 180) % 360] += 1
    if votes:
        return max(votes, key=lambda r: (votes[r], -r))
    if not free:
        return 0
    i, j = min(free, key=lambda c: (c[0] * GRID_M - anchor[0]) ** 2 + (c[1] * GRID_M - anchor[1])
               ** 2)
    dx, dy = i * GRID_M - anchor[0], j * GRID_M - anchor[1]
    if abs(dx) > abs(dy):
        return 90 if dx > 0 else 270
    return 0 if dy > 0 else 180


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
    _embed(specs, free)
    _separate(specs)
    walls, bounds = _walls(ev, free, specs)
    top = max([s.top for s in specs.values()] + [2.5])
    return FloorPlanModel(ev.name, room_type(ev.name), ev.floor, free, specs, bounds, walls,
                          round(top + 0.2, 2))


def _initial(ev: FloorPlanEvidence, f: FixedEvidence, free: frozenset[Cell]) -> FixedSpec:
    anchor = ev.anchor(f.object_id)
    facing = facing_of(f, anchor, free)
    t = template(f.object_type)
    rect = oriented(anchor[0], anchor[1], t.width, t.depth, facing)
    return FixedSpec(f.object_id, f.object_type, anchor, facing, [rect], 0.0, t.height,
                     t.level if not t.relative else anchor[2] + t.level)


OPEN_AT_START: tuple[str, ...] = ('Box',)  # experts put things into boxes without opening them


def _footprint(spec: FixedSpec, free: frozenset[Cell]) -> None:
    """Grow to the contents, cut away free cells."""
    ax, ay, _ = spec.anchor
    if spec.object_type == 'CounterTop':
        spec.rects = _counter_rects(spec, free)
        return
    rect = spec.rects[0]
    t = template(spec.object_type)
    for _type, (x, y, _z) in spec.contents:
        if distance(rect, x, y) <= max(t.reach_m, 0.05):
            rect = cover(rect, x, y, 0.04)
    clipped = clip_to_blocked(rect, free, (ax, ay))
    if clipped is None:
        half = MIN_SIZE_M / 2
        clipped = (ax - half, ay - half, ax + half, ay + half)
    spec.rects = [clipped]


def _counter_rects(spec: FixedSpec, free: frozenset[Cell]) -> list[Rect]:
    """Blocked cells under the counter's contents and position, gaps of up to two cells closed."""
    cells = {(round(x / GRID_M), round(y / GRID_M)) for _t, (x, y, _z) in spec.contents}
    cells.add((round(spec.anchor[0] / GRID_M), round(spec.anchor[1] / GRID_M)))
    cells = {c for c in cells if c not in free}
    for _ in range(2):
        added = set()
        for i, j in cells:
            for di, dj in ((1, 0), (0, 1)):
                for gap in (2, 3):
                    far = (i + di * gap, j + dj * gap)
                    if far in cells:
                        between = [(i + di * k, j + dj * k) for k in range(1, gap)]
                        if not any(b in free for b in between):
                            added.update(between)
        cells |= added
    return tile_cells(cells) if cells else [cell_rect(round(spec.anchor[0] / GRID_M),
                                                      round(spec.anchor[1] / GRID_M))]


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
            spec.z0, spec.height, spec.level = 0.0, max(t.height, az + 0.15), 0.1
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
            spec.z0 = max(0.0, az - 0.065)
            spec.height, spec.level = t.height, spec.z0 + 0.015
        elif kind == 'SinkBasin':
            spec.z0, spec.height, spec.level = max(0.0, az - 0.02), t.height, az
        elif kind == 'Faucet':
            spec.z0, spec.height, spec.level = max(0.0, az - 0.12), t.height, az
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
        if spec.object_type in EMBEDDED:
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
                host.holes.append(spec.rect)
                spec.height = max(spec.height, host.level - spec.z0)
            elif spec.object_type == 'StoveBurner':
                spec.z0 = max(spec.z0, host.level)
                spec.level = spec.z0 + spec.height


def _support(spec: FixedSpec, specs: dict[str, FixedSpec]) -> FixedSpec | None:
    ax, ay, az = spec.anchor
    for h in specs.values():
        if h.object_type in HOSTS and abs(h.level - az) < 0.25 and any(
                contains(r, ax, ay, 0.05) for r in h.rects):
            return h
    return None


def _proud(spec: FixedSpec, host: FixedSpec, free: frozenset[Cell]) -> Rect:
    """Footprint of a drawer / cabinet whose front is 1 cm in front of its host's front."""
    ax, ay, _ = spec.anchor
    rect = min(host.rects, key=lambda r: distance(r, ax, ay))
    f = spec.facing_deg
    t = template(spec.object_type)
    front = front_edge(rect, f) + PROUD_M * (1 if f in (0, 90) else -1)
    di, dj = heading(f)
    back = front - t.depth * (di + dj)
    lateral = spec.rect
    if f % 180 == 0:
        out = (lateral[0], min(front, back), lateral[2], max(front, back))
    else:
        out = (min(front, back), lateral[1], max(front, back), lateral[3])
    clipped = clip_to_blocked(out, free, (ax, ay))
    return clipped if clipped is not None else spec.rect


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


def _split(a: FixedSpec, b: FixedSpec) -> tuple[Rect, Rect]:
    ra, rb = a.rect, b.rect
    options = []
    for axis in (0, 1):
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
