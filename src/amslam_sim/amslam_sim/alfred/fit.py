"""Fit a replica of one ALFRED floor plan: free cells, fixed objects' footprints and heights, walls.

Steps of :func:`fit` (details in docs/alfred_replica.md):

- **Free cells**: the layout file's cells, the start cells and every cell the experts walk
  through (:class:`~amslam_sim.alfred.evidence.FloorPlanEvidence`). Nothing else is navigable.
- **Facing** (:func:`~amslam_sim.alfred.spec.facing_of`): the side the experts stand on; drawers
  and cabinets, opened from beside them, face the free floor (later: their furniture's front).
- **Contents**: every movable object's start position in every trajectory of the floor plan is
  assigned to the fixed receptacle that holds it (labelled by the experts' pickups where known,
  else the receptacle whose height window fits best, see :mod:`amslam_sim.alfred.templates`).
- **Footprints**: the class's typical size around the objectId's position, grown to hold the
  receptacle's contents, then cut back until no free cell's centre is within CLEARANCE_M.
- **Heights**: from the objectId's height and the class's vertical rule, or, for furniture
  standing on the floor, from the heights of its contents.
- **Parts** (:mod:`amslam_sim.alfred.parts`): counter tops, built-in drawers and cabinets,
  sinks; openable objects and floor-standing furniture kept from overlapping.
- **Walls**: blocked cells outside the room (one cell around free cells and footprints, gaps of
  up to WALL_GAP_CELLS closed) that the border of the room box reaches are wall to the ceiling.
- **Sight lines** (:mod:`amslam_sim.alfred.carve`): what AI2-THOR showed an expert, no fixed
  object or wall hides.
"""

from __future__ import annotations

import statistics
from collections import deque

from amslam_sim.alfred.carve import carve
from amslam_sim.alfred.evidence import FixedEvidence, FloorPlanEvidence
from amslam_sim.alfred.parts import (
    below_basins,
    counter_regions,
    embed,
    separate,
    separate_openables,
)
from amslam_sim.alfred.rects import (
    Rect,
    cell_rect,
    cells_under,
    clip_to_blocked,
    cover,
    distance,
    oriented,
    overlap,
    tile_cells,
)
from amslam_sim.alfred.spec import (
    CLEARANCE_M,
    MIN_SIZE_M,
    PROUD_M,
    WALL_GAP_CELLS,
    Cell,
    FixedSpec,
    FloorPlanModel,
    best_receptacle,
    cell_of,
    facing_of,
    fits_height,
    room_type,
)
from amslam_sim.alfred.templates import template
from amslam_sim.world.geometry import heading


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
    counter_regions(specs, free)
    embed(specs, free)
    separate_openables(specs)
    below_basins(specs)
    separate(specs)
    walls, bounds = _walls(ev, free, specs)
    top = round(max([s.top for s in specs.values()] + [2.5]) + 0.2, 2)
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
            median = _median_level(spec)
            spec.z0, spec.height = 0.0, max(0.3, az + 0.12)
            spec.level = min(max(0.05, median if median is not None else az - 0.2),
                             spec.height - 0.1)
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
        elif kind == 'Faucet':  # from below its anchor down to the counter (see alfred_parts.embed)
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
        taken.add(cell_of(x, y))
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
