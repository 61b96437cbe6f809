"""Build the replica :class:`~amslam_sim.world.scene.Scene` of one ALFRED trajectory.

The fixed part comes from the floor plan's :class:`~amslam_sim.alfred.fit.FloorPlanModel`; the
trajectory adds its movable objects (``object_poses``: each entry is one instance, standing on or
in the receptacle that holds it), ``object_toggles``, ``dirty_and_empty`` and the start pose
(``init_action``). objectIds are ALFRED's. Heights are metres above the floor.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from amslam_common.objects import KINDS, kind
from amslam_sim.alfred.coords import floor_height, start_pose, thor_position, to_world
from amslam_sim.alfred.evidence import movable_ids, pickup_parents
from amslam_sim.alfred.rects import Rect, contains, distance, subtract_all
from amslam_sim.alfred.rules import AlfredTables, scene_rules
from amslam_sim.alfred.spec import (
    OPEN_AT_START,
    TOP_SLAB_M,
    FixedSpec,
    FloorPlanModel,
    parent_spec,
)
from amslam_sim.alfred.templates import template
from amslam_sim.world.geometry import GRID_M, Box, FurnitureFrame, Surface, heading
from amslam_sim.world.scene import Pose, Scene, SceneObject
from amslam_sim.world.scene_builder import SceneBuilder, floor_grid, make_object
from amslam_sim.world.shapes import GAP, block

Vec3 = tuple[float, float, float]
BASINS = ('SinkBasin', 'BathtubBasin')
# One door: it opens on the side away from where the experts stand (AI2-THOR showed them the
# inside from there).
SINGLE_DOOR = ('Microwave',)
# Open containers whose contents lie on each other: an object keeps its height from the data.
HEAPS = ('GarbageCan', 'LaundryHamper', 'BathtubBasin', 'SinkBasin')
_TABLE_LIKE = ('Dresser', 'Desk', 'SideTable', 'TVStand', 'DiningTable', 'CoffeeTable')
LEG_M = 0.05
LEAN_M = 0.08


# ---------------------------------------------------------------------------------------------
# Fixed objects


def _box(r: Rect, z0: float, z1: float) -> Box:
    return Box.of(r[0], r[1], z0, r[2], r[3], max(z1, z0 + 0.005))


def _surface(r: Rect, z: float, inset: float = 0.0) -> Surface:
    return Surface(r[0] + inset, r[1] + inset, r[2] - inset, r[3] - inset, z)


def _counter(spec: FixedSpec, specs: dict[str, FixedSpec]) -> SceneObject:
    """Top slabs over the footprint (holes for basins), solid base where nothing is built in."""
    top = spec.level
    slabs = subtract_all(spec.rects, spec.holes)
    hosted = [specs[h].rect for h in spec.hosted]
    base = subtract_all(spec.rects, [*hosted, *spec.holes])
    boxes = [_box(r, top - TOP_SLAB_M, top) for r in slabs]
    boxes += [_box((r[0] + GAP, r[1] + GAP, r[2] - GAP, r[3] - GAP), 0.0,
                   top - TOP_SLAB_M - GAP) for r in base
              if r[2] - r[0] > 3 * GAP and r[3] - r[1] > 3 * GAP]
    surfaces = [_surface(r, top) for r in slabs]
    return SceneObject(spec.object_id, spec.object_type, shape=boxes, surfaces=surfaces,
                       facing_deg=spec.facing_deg, blocks_floor=True)


def _table_top(spec: FixedSpec) -> SceneObject:
    """Furniture with drawers / cabinets built in: a top on four legs (the drawers fill it)."""
    r = spec.rect
    top = spec.level
    boxes = [_box(r, top - TOP_SLAB_M, top)]
    for x0, y0 in ((r[0], r[1]), (r[2] - LEG_M, r[1]), (r[0], r[3] - LEG_M),
                   (r[2] - LEG_M, r[3] - LEG_M)):
        boxes.append(_box((x0, y0, x0 + LEG_M, y0 + LEG_M), 0.0, top - TOP_SLAB_M - GAP))
    return SceneObject(spec.object_id, spec.object_type, shape=boxes, surfaces=[_surface(r, top)],
                       facing_deg=spec.facing_deg, blocks_floor=True)


def _bed(spec: FixedSpec) -> SceneObject:
    r, f = spec.rect, spec.facing_deg
    frame = FurnitureFrame(*r, facing_deg=f)
    w, d, top = frame.width, frame.depth, spec.level
    boxes = [frame.box(0, w, 0, d - 0.08 - GAP, 0.0, top),
             frame.box(0, w, d - 0.08, d, 0.0, max(spec.height, top + 0.3))]
    return SceneObject(spec.object_id, spec.object_type, shape=boxes,
                       surfaces=[frame.surface(0.03, w - 0.03, 0.03, d - 0.12, top)],
                       facing_deg=f, blocks_floor=True)


def _toilet(spec: FixedSpec) -> SceneObject:
    """Bowl and seat at the front; the tank, whose lid holds things, behind the anchor."""
    r, f = spec.rect, spec.facing_deg
    frame = FurnitureFrame(*r, facing_deg=f)
    w, d, top = frame.width, frame.depth, spec.level
    di, dj = heading(f)
    ahead = (r[2] if di > 0 else r[0] if di < 0 else r[3] if dj > 0 else r[1])
    front_to_anchor = abs(ahead - (spec.anchor[0] if di else spec.anchor[1]))
    split = min(max(0.15, front_to_anchor - 0.05), d - 0.15)
    seat_h = min(0.45, top - 0.1)
    boxes = [frame.box(0.05, w - 0.05, 0, split - GAP, 0.0, seat_h),
             frame.box(0, w, split, d, 0.0, top)]
    surfaces = [frame.surface(0.01, w - 0.01, split + 0.01, d - 0.01, top),
                frame.surface(0.06, w - 0.06, 0.02, split - 0.02, seat_h)]
    return SceneObject(spec.object_id, spec.object_type, shape=boxes, surfaces=surfaces,
                       facing_deg=f, blocks_floor=True)


def _shelf_board(spec: FixedSpec) -> SceneObject:
    """A board (every piece left by the sight lines) with its top as surface."""
    return SceneObject(spec.object_id, spec.object_type,
                       shape=[_box(r, spec.level - 0.03, spec.level) for r in spec.rects],
                       surfaces=[_surface(r, spec.level) for r in spec.rects],
                       facing_deg=spec.facing_deg)


def _options(spec: FixedSpec) -> dict[str, Any]:
    if spec.object_type == 'Cabinet':
        return {'bottom': max(0.02, spec.level - spec.z0)}
    if spec.object_type in ('Sofa', 'ArmChair'):
        return {'seat_h': max(0.2, min(spec.level, spec.height - 0.2))}
    return {}


def fixed_object(spec: FixedSpec, specs: dict[str, FixedSpec]) -> SceneObject:
    """The world-model object of a fixed object."""
    t = spec.object_type
    if t == 'CounterTop':
        return _counter(spec, specs)
    if t in _TABLE_LIKE and spec.hosted:
        return _table_top(spec)
    if t == 'Bed':
        return _bed(spec)
    if t == 'Shelf':
        return _shelf_board(spec)
    if t == 'Toilet':
        return _toilet(spec)
    blocks = template(t).floor_standing and spec.host is None
    try:
        obj = make_object(t, spec.rect, spec.z0, spec.height, facing_deg=spec.facing_deg,
                          blocks_floor=blocks, **_options(spec))
    except ValueError:  # too small for the class's shape: one box
        built = block(FurnitureFrame(*spec.rect, facing_deg=spec.facing_deg), spec.z0, spec.height,
                      object_type=t)
        obj = SceneObject(spec.object_id, t, shape=built.shape, surfaces=built.surfaces,
                          facing_deg=spec.facing_deg, blocks_floor=blocks)
    if t == 'Drawer':
        obj.surfaces = [dataclasses.replace(s, clearance=math.inf) for s in obj.surfaces]
    if t in SINGLE_DOOR and spec.viewer_right_m() > 0:
        obj.shape_open = _mirror_doors(obj, spec)
    return dataclasses.replace(obj, object_id=spec.object_id)


def _mirror_doors(obj: SceneObject, spec: FixedSpec) -> list[Box]:
    """Open shape with its door(s) (what sticks out of the front) hinged on the other side, so
    that the door does not stand between the experts' side and the inside."""
    closed = obj.closed_bbox
    f = spec.facing_deg % 360
    axis = 0 if f in (0, 180) else 1
    centre = closed.centre[axis]
    out = []
    for b in obj.shape_open:
        outside = (b.lo[1] >= closed.hi[1] - 1e-6 if f == 0 else b.hi[1] <= closed.lo[1] + 1e-6
                   if f == 180 else b.lo[0] >= closed.hi[0] - 1e-6 if f == 90
                   else b.hi[0] <= closed.lo[0] + 1e-6)
        if not outside:
            out.append(b)
            continue
        lo, hi = list(b.lo), list(b.hi)
        lo[axis], hi[axis] = 2 * centre - b.hi[axis], 2 * centre - b.lo[axis]
        out.append(Box((lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2])))
    return out


def wall_object(index: int, r: Rect, height: float) -> SceneObject:
    return SceneObject(f'Wall|replica|{index}', 'Wall', shape=[_box(r, 0.0, height)])


# ---------------------------------------------------------------------------------------------
# Movable objects


def _size(object_type: str, yaw_deg: float) -> Vec3:
    sx, sy, sz = kind(object_type).size
    turned = round(yaw_deg / 90.0) % 2 == 1
    return (sy, sx, sz) if turned else (sx, sy, sz)


def _parent_surface(obj: SceneObject, x: float, y: float, z: float) -> Surface | None:
    """The surface of a receptacle an object at (x, y, z) rests on: the nearest by height off
    the surface plus horizontal distance to it."""
    if not obj.surfaces:
        return None
    return min(obj.surfaces, key=lambda s: abs(s.z - z) + distance((s.x0, s.y0, s.x1, s.y1), x, y))


def _clamp(v: float, lo: float, hi: float) -> float:
    return (lo + hi) / 2 if lo > hi else min(max(v, lo), hi)


def _rest_on(surface: Surface, x: float, y: float, size: Vec3) -> tuple[float, float, float]:
    """Centre (x, y) kept on the surface (when it fits) and the base height."""
    hx, hy = size[0] / 2, size[1] / 2
    return (_clamp(x, surface.x0 + hx, surface.x1 - hx),
            _clamp(y, surface.y0 + hy, surface.y1 - hy), surface.z + 0.001)


@dataclasses.dataclass
class _Movable:
    object_id: str
    object_type: str
    pos: Vec3
    yaw: float


def _movables(traj: dict[str, Any], floor: float) -> list[_Movable]:
    ids = movable_ids(traj)
    poses = traj['scene']['object_poses']
    out = []
    for oid, k in ids.items():
        p, rot = poses[k]['position'], poses[k]['rotation']
        type_name = poses[k]['objectName'].split('_')[0]
        if type_name not in KINDS:
            continue
        pos = to_world((float(p['x']), float(p['y']), float(p['z'])), floor)
        out.append(_Movable(oid, type_name, pos, float(rot.get('y', 0.0))))
    return out


def _support(m: _Movable, placed: dict[str, SceneObject], poses: dict[str, Vec3],
             tables: AlfredTables) -> SceneObject | None:
    """The placed movable object this one lies in or on, judged at their positions in the
    data: the highest whose box (at its data position) holds (x, y) (within LEAN_M of a movable
    receptacle that takes it: a spoon leaning in a cup) and whose base is below the object."""
    x, y, z = m.pos
    best: tuple[float, str, SceneObject] | None = None
    for oid, obj in placed.items():
        b, (px, py, pz) = obj.bbox, poses[oid]
        hx, hy, h = b.size[0] / 2, b.size[1] / 2, b.size[2]
        slack = LEAN_M if tables.accepts_type(obj.object_type, m.object_type) else 0.02
        if abs(x - px) > hx + slack or abs(y - py) > hy + slack:
            continue
        if not pz - 0.02 <= z <= pz + h + 0.12:
            continue
        if best is None or (pz + h, oid) > best[:2]:
            best = (pz + h, oid, obj)
    return best[2] if best else None


def _fixed_parent(m: _Movable, model: FloorPlanModel,
                  objects: dict[str, SceneObject]) -> SceneObject | None:
    spec = parent_spec(model.specs.values(), *m.pos)
    obj = objects.get(spec.object_id) if spec is not None else None
    return obj if obj is not None and obj.surfaces else None


def place_movables(traj: dict[str, Any], model: FloorPlanModel, objects: dict[str, SceneObject],
                   tables: AlfredTables) -> list[SceneObject]:
    """The trajectory's movable objects resting where the data puts them."""
    floor = floor_height(traj)
    movables = sorted(_movables(traj, floor), key=lambda m: (m.pos[2], m.object_id))
    candidates = {oid: thor_position(oid) for oid, o in objects.items() if o.kind.openable}
    known = pickup_parents(traj, candidates)  # where the experts take things out of
    placed: dict[str, SceneObject] = {}
    poses: dict[str, Vec3] = {}
    for m in movables:
        size = _size(m.object_type, m.yaw)
        support = _support(m, placed, poses, tables)
        holder = support if support is not None and support.surfaces and \
            support.kind.movable_receptacle else None
        parent = holder or _fixed_parent(m, model, objects)
        inside = objects.get(known.get(m.object_id, ''))
        if inside is not None and inside.kind.openable and inside.surfaces and \
                parent is not inside and holder is None:
            parent = inside  # the expert opened that one to take it out
        if parent is None and support is not None:
            parent = objects.get(support.parent or '') or placed.get(support.parent or '')
        x, y, z = m.pos
        if parent is not None:
            surface = _parent_surface(parent, x, y, z)
            if surface is not None:
                pose_z = z
                x, y, z = _rest_on(surface, x, y, size)
                if parent.object_type in HEAPS:  # on what else lies in it, as in the data
                    z = max(z, min(pose_z, parent.bbox.hi[2] - size[2] / 2))
        else:
            z = max(0.0, z)
        if support is not None and holder is None:
            z = max(z, support.bbox.hi[2] + 0.001)
        footprint = (x - size[0] / 2, y - size[1] / 2, x + size[0] / 2, y + size[1] / 2)
        obj = make_object(m.object_type, footprint, z, size[2],
                          parent=parent.object_id if parent is not None else None,
                          blocks_floor=False)
        obj = dataclasses.replace(obj, object_id=m.object_id)
        placed[m.object_id] = obj
        poses[m.object_id] = m.pos
    return list(placed.values())


# ---------------------------------------------------------------------------------------------
# The scene


def _apply_states(objects: dict[str, SceneObject], traj: dict[str, Any]) -> None:
    toggles = {t['objectType']: bool(t['isOn']) for t in traj['scene'].get('object_toggles', [])}
    dirty = bool(traj['scene'].get('dirty_and_empty'))
    for obj in objects.values():
        if obj.object_type in toggles:
            obj.is_toggled = toggles[obj.object_type]
        if dirty and obj.kind.dirtyable:
            obj.is_dirty = True
        if obj.object_type in OPEN_AT_START and obj.kind.openable:
            obj.is_open = True


def _link_faucets(objects: dict[str, SceneObject]) -> None:
    basins = [o for o in objects.values() if o.object_type in BASINS]
    for faucet in (o for o in objects.values() if o.object_type == 'Faucet'):
        if basins:
            c = faucet.bbox.centre
            nearest = min(basins, key=lambda b: math.hypot(b.bbox.centre[0] - c[0],
                                                           b.bbox.centre[1] - c[1]))
            faucet.controls = nearest.object_id


def build_scene(traj: dict[str, Any], model: FloorPlanModel, tables: AlfredTables) -> Scene:
    """The replica scene of one trajectory."""
    lo_x, lo_y, hi_x, hi_y = model.bounds
    bounds = Box.of(lo_x, lo_y, 0.0, hi_x, hi_y, model.ceiling_m)
    grid, origin = floor_grid(bounds)
    floor = np.zeros_like(grid)
    for i, j in model.free:
        a, b = i - origin[0], j - origin[1]
        if 0 <= a < floor.shape[0] and 0 <= b < floor.shape[1]:
            floor[a, b] = True
    builder = SceneBuilder(f'alfred/{model.name}', model.room_type, bounds, floor=floor,
                           origin=origin, layout_key=('alfred', model.name))
    objects = builder.objects
    for spec in model.specs.values():
        if spec.object_type in KINDS:
            objects[spec.object_id] = fixed_object(spec, model.specs)
    for k, r in enumerate(model.walls):
        wall = wall_object(k, r, model.ceiling_m)
        objects[wall.object_id] = wall
    for obj in place_movables(traj, model, objects, tables):
        objects[obj.object_id] = obj
    _apply_states(objects, traj)
    _link_faucets(objects)
    s = start_pose(traj)
    scene = builder.build(Pose(s.i, s.j, s.rotation_deg, s.horizon_deg))
    scene.rules = scene_rules(tables)
    return scene


def free_grid(scene: Scene) -> set[tuple[int, int]]:
    """Cells (i, j) of a scene's floor grid that are floor."""
    return {(int(a) + scene.origin[0], int(b) + scene.origin[1])
            for a, b in np.argwhere(scene.floor)}


def cell_centre(i: int, j: int) -> tuple[float, float]:
    return i * GRID_M, j * GRID_M


def is_on(rect: Rect, x: float, y: float) -> bool:
    return contains(rect, x, y)
