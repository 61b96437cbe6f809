"""Furniture other fixed objects are part of, and fixed objects kept apart: steps of the fit.

Counter tops (the blocked cells of what lies on them and of what they hold), drawers and
cabinets built into furniture (fronts 1 cm proud of its front), sinks (holes in the counters over
them), and the rules that keep openable objects and floor-standing furniture from overlapping.
Called by :func:`amslam_sim.alfred.fit.fit`.
"""

from __future__ import annotations

from amslam_sim.alfred.rects import (
    Rect,
    cell_rect,
    cells_under,
    clip_to_blocked,
    distance,
    front_edge,
    grow,
    intersect,
    subtract_all,
    tile_cells,
)
from amslam_sim.alfred.spec import (
    BASIN_RIM_M,
    BASIN_WALL_M,
    CLEARANCE_M,
    OPENABLE_FIXED,
    PROUD_M,
    TOP_SLAB_M,
    Cell,
    FixedSpec,
    cell_of,
)
from amslam_sim.alfred.templates import EMBEDDED, HOSTS, template
from amslam_sim.alfred.views import rim_footprint
from amslam_sim.world.geometry import heading

SUPPORTED: tuple[str, ...] = ('SinkBasin', 'StoveBurner', 'Faucet', 'Microwave',
                              'CoffeeMachine', 'Toaster')


def _centre(r: Rect) -> tuple[float, float]:
    return (r[0] + r[2]) / 2, (r[1] + r[3]) / 2


def _near(cell: Cell, cells: set[Cell], reach: int) -> bool:
    return any((cell[0] + di, cell[1] + dj) in cells
               for di in range(-reach, reach + 1) for dj in range(-reach, reach + 1))


def counter_regions(specs: dict[str, FixedSpec], free: frozenset[Cell]) -> None:
    """Counter tops: the blocked cells of their contents and position, of what stands on or in
    them (sinks, burners, appliances at counter height) and of the cabinets and drawers under
    them, gaps of up to two cells closed."""
    counters = [s for s in specs.values() if s.object_type == 'CounterTop']
    regions: dict[str, set[Cell]] = {}
    for c in counters:
        cells = {cell_of(x, y) for _t, (x, y, _z) in c.contents}
        cells.add(cell_of(c.anchor[0], c.anchor[1]))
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
        cell = cell_of(spec.anchor[0], spec.anchor[1])
        near = [c for c in fits if _near(cell, regions[c.object_id], 2 if t in SUPPORTED else 1)]
        if not near:
            continue
        best = min(near, key=lambda c: (c.anchor[0] - spec.anchor[0]) ** 2
                   + (c.anchor[1] - spec.anchor[1]) ** 2)
        regions[best.object_id].update(cl for cl in cells_under(spec.rect) if cl not in free)
    for c in counters:
        tiles = _tile_region(regions[c.object_id], free) or [cell_rect(*cell_of(*c.anchor[:2]))]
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


def embed(specs: dict[str, FixedSpec], free: frozenset[Cell]) -> None:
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
    """A basin's opening where the experts' views put it (:mod:`amslam_sim.alfred.views`),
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
            if any(cell_of(x + dj * w, y - di * w) in free for w in (-0.2, 0.0, 0.2)):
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


def _z_overlap(a: FixedSpec, b: FixedSpec) -> bool:
    return min(a.top, b.top) - max(a.z0, b.z0) > 0.02


def separate_openables(specs: dict[str, FixedSpec]) -> None:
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


def below_basins(specs: dict[str, FixedSpec]) -> None:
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


def separate(specs: dict[str, FixedSpec]) -> None:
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
