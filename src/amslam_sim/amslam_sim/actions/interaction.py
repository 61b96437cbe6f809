"""Interaction actions: which object a mask means, and what the action does to the world.

Target choice follows ALFRED's ``va_interact``: the IoU of the given mask with every instance mask
of the current frame, best first; the held object, objects without the action's affordance and
objects farther than the visibility distance are dropped; the best remaining one is the target.
Distances are AI2-THOR's: horizontal, from the agent's vertical axis to the nearest visible pixel
of the object (metres).

State changes follow ALFRED: Heat = ToggleObjectOn of a closed Microwave heats what is in it;
Cool = CloseObject of a Fridge cools what is in it; Clean = ToggleObjectOn of a Faucet cleans what
is in its SinkBasin (and whatever is put in the basin while the water runs); SliceObject with a
Knife or ButterKnife in hand replaces the object by its pieces. Heated / cooled / cleaned flags
are never cleared again (ALFRED keeps them in sets).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from amslam_common.objects import KNIFE_TYPES, SLICED_INTO, ObjectKind
from amslam_sim.actions.placement import find_placement, put
from amslam_sim.render.renderer import RenderedFrame
from amslam_sim.world.catalogue import accepts, door_sweep_cells
from amslam_sim.world.geometry import GRID_M, Box, FurnitureFrame, heading
from amslam_sim.world.scene import Scene, SceneObject
from amslam_sim.world.shapes import GAP, block

AFFORDANCE: dict[str, Callable[[ObjectKind], bool]] = {
    'PickupObject': lambda k: k.pickupable,
    'PutObject': lambda k: k.receptacle,
    'OpenObject': lambda k: k.openable,
    'CloseObject': lambda k: k.openable,
    'ToggleObjectOn': lambda k: k.toggleable,
    'ToggleObjectOff': lambda k: k.toggleable,
    'SliceObject': lambda k: k.sliceable,
}
AFFORDANCE_WORDS = {
    'PickupObject': 'pickupable', 'PutObject': 'a receptacle', 'OpenObject': 'openable',
    'CloseObject': 'openable', 'ToggleObjectOn': 'toggleable', 'ToggleObjectOff': 'toggleable',
    'SliceObject': 'sliceable',
}


@dataclass
class Context:
    """What an interaction sees: the world, the current frame and the agent."""

    scene: Scene
    frame: RenderedFrame
    agent_xy: tuple[float, float]
    held: str | None
    visibility_m: float
    points: Callable[[np.ndarray], np.ndarray] | None = None  # bool [H, W] -> [K, 3] world

    def aim(self, obj: SceneObject, mask: np.ndarray) -> tuple[float, float, float] | None:
        """Where the mask points on an object: mean world point of its upward faces under the
        mask (or of all its pixels under the mask), None when unknown."""
        if self.points is None:
            return None
        sel = mask & (self.frame.instance_ids == obj.instance_id)
        up = sel & (self.frame.face == 5)
        pts = self.points(up if up.any() else sel)
        return tuple(pts.mean(axis=0)) if len(pts) else None


@dataclass(frozen=True)
class Outcome:
    success: bool
    message: str
    target: str | None = None


# ---------------------------------------------------------------------------------------------
# Target choice


def instance_ious(ids: np.ndarray, mask: np.ndarray) -> list[tuple[int, float]]:
    """(instance id, IoU) of every instance under the mask, best IoU first (ties: lower id)."""
    flat = ids.ravel()
    n = int(flat.max()) + 1
    inter = np.bincount(flat[mask.ravel()], minlength=n)
    area = np.bincount(flat, minlength=n)
    cand = np.flatnonzero(inter)
    iou = inter[cand] / (area[cand] + int(mask.sum()) - inter[cand])
    order = sorted(range(len(cand)), key=lambda k: (-iou[k], cand[k]))
    return [(int(cand[k]), float(iou[k])) for k in order]


def object_distance(ctx: Context, instance_id: int) -> float:
    """Horizontal metres to the nearest visible pixel of an instance (inf if not seen)."""
    sel = ctx.frame.instance_ids == instance_id
    return float(ctx.frame.reach[sel].min()) if sel.any() else float('inf')


def choose_target(ctx: Context, action: str, mask: np.ndarray) -> tuple[SceneObject | None, str]:
    """The target object, or None and why not."""
    by_iid = ctx.scene.by_instance()
    fits = AFFORDANCE[action]
    too_far: tuple[str, float] | None = None
    for iid, _iou in instance_ious(ctx.frame.instance_ids, mask):
        obj = by_iid.get(iid)
        if obj is None or obj.object_id == ctx.held or not fits(obj.kind):
            continue
        dist = object_distance(ctx, iid)
        if dist > ctx.visibility_m:
            too_far = too_far or (obj.object_id, dist)
            continue
        return obj, ''
    if too_far is not None:
        return None, (f'bad interact mask: the best {AFFORDANCE_WORDS[action]} object under it, '
                      f'{too_far[0]}, is {too_far[1]:.2f} m away (visibility distance '
                      f'{ctx.visibility_m:.2f} m)')
    return None, (f'bad interact mask: no visible {AFFORDANCE_WORDS[action]} object under the '
                  f'mask for {action}')


# ---------------------------------------------------------------------------------------------
# Door clearance


def sweep_cells(obj: SceneObject, scene: Scene | None = None) -> int:
    """Depth of an object's door sweep in cells (the scene's rules first, else the catalogue)."""
    table = scene.rules.door_sweep_cells if scene is not None else None
    return door_sweep_cells(obj.object_type) if table is None else table.get(obj.object_type, 0)


def sweep_rect(obj: SceneObject, scene: Scene | None = None) -> \
        tuple[float, float, float, float] | None:
    """World rectangle (x0, y0, x1, y1) swept by the object's door(s), or None."""
    cells = sweep_cells(obj, scene)
    if not cells:
        return None
    b, reach = obj.closed_bbox, cells * GRID_M
    nx, ny = heading(obj.facing_deg)
    x0, y0, x1, y1 = b.lo[0], b.lo[1], b.hi[0], b.hi[1]
    if nx > 0:
        return x1, y0, x1 + reach, y1
    if nx < 0:
        return x0 - reach, y0, x0, y1
    if ny > 0:
        return x0, y1, x1, y1 + reach
    return x0, y0 - reach, x1, y0


def in_sweep(obj: SceneObject, xy: tuple[float, float], scene: Scene | None = None) -> bool:
    rect = sweep_rect(obj, scene)
    if rect is None:
        return False
    x, y = xy
    return rect[0] < x < rect[2] and rect[1] < y < rect[3]


def _sweep_message(obj: SceneObject, verb: str, scene: Scene | None = None) -> str:
    cells = sweep_cells(obj, scene)
    return (f'cannot {verb} {obj.object_id}: the agent stands in its door\'s sweep ({cells} '
            f'cell{"s" if cells > 1 else ""} in front of it); back up first')


# ---------------------------------------------------------------------------------------------
# State changes


def _mark(scene: Scene, container: str, field: str) -> None:
    for obj in scene.descendants(container):
        setattr(obj, field, True)
        if field == 'is_clean':
            obj.is_dirty = False


def _faucet_running_into(scene: Scene, basin_id: str) -> bool:
    return any(o.controls == basin_id and o.is_toggled for o in scene.objects.values())


def _shift_contents(scene: Scene, obj: SceneObject, sign: float) -> None:
    d = tuple(sign * v for v in obj.open_shift)
    if not any(d):
        return
    obj.surfaces = [s.translated(d) for s in obj.surfaces]  # type: ignore[arg-type]
    for child in scene.children(obj.object_id):
        scene.move(child.object_id, d)  # type: ignore[arg-type]


def pickup(ctx: Context, obj: SceneObject) -> Outcome:
    obj.is_picked_up = True
    obj.parent = None
    ctx.scene.touch()
    return Outcome(True, f'picked up {obj.object_id}', obj.object_id)


def scene_accepts(scene: Scene, receptacle_type: str, object_type: str) -> bool:
    """Receptacle acceptance: the scene's rules when it has a table, else the catalogue's."""
    table = scene.rules.accepts
    if table is None:
        return accepts(receptacle_type, object_type)
    return object_type in table.get(receptacle_type, frozenset())


def put_object(ctx: Context, recep: SceneObject, mask: np.ndarray | None = None) -> Outcome:
    """Put the held object where the mask points on the receptacle (nearest free spot on the
    surface closest below that point), else nearest the agent."""
    scene, held = ctx.scene, ctx.scene.get(ctx.held)  # type: ignore[arg-type]
    if not scene_accepts(scene, recep.object_type, held.object_type):
        return Outcome(False, f'{recep.object_type} does not accept {held.object_type}',
                       recep.object_id)
    if recep.kind.openable and not recep.is_open:
        return Outcome(False, f'{recep.object_id} is closed: open it first', recep.object_id)
    aim = ctx.aim(recep, mask) if mask is not None else None
    spot = find_placement(scene, recep, held.closed_bbox.size,
                          prefer=aim[:2] if aim else ctx.agent_xy,
                          prefer_z=aim[2] if aim else None,
                          turn=not scene.children(held.object_id), ignore=held.object_id,
                          lie_down=True)
    if spot is None:
        return Outcome(False, f'no free space for {held.object_type} in/on {recep.object_id}',
                       recep.object_id)
    put(scene, held, recep, spot)
    held.is_picked_up = False
    if recep.object_type == 'SinkBasin' and _faucet_running_into(scene, recep.object_id):
        _mark(scene, recep.object_id, 'is_clean')
        held.is_clean, held.is_dirty = True, False
    return Outcome(True, f'put {held.object_id} in/on {recep.object_id}', recep.object_id)


def open_object(ctx: Context, obj: SceneObject) -> Outcome:
    if obj.is_open:
        return Outcome(False, f'{obj.object_id} is already open', obj.object_id)
    if in_sweep(obj, ctx.agent_xy, ctx.scene):
        return Outcome(False, _sweep_message(obj, 'open', ctx.scene), obj.object_id)
    if obj.object_type == 'Microwave' and obj.is_toggled:
        obj.is_toggled = False
    obj.is_open = True
    _shift_contents(ctx.scene, obj, 1.0)
    ctx.scene.touch()
    return Outcome(True, f'opened {obj.object_id}', obj.object_id)


def close_object(ctx: Context, obj: SceneObject) -> Outcome:
    if not obj.is_open:
        return Outcome(False, f'{obj.object_id} is already closed', obj.object_id)
    if in_sweep(obj, ctx.agent_xy, ctx.scene):
        return Outcome(False, _sweep_message(obj, 'close', ctx.scene), obj.object_id)
    obj.is_open = False
    _shift_contents(ctx.scene, obj, -1.0)
    if obj.object_type == 'Fridge':
        _mark(ctx.scene, obj.object_id, 'is_cooled')
    ctx.scene.touch()
    return Outcome(True, f'closed {obj.object_id}', obj.object_id)


def toggle_on(ctx: Context, obj: SceneObject) -> Outcome:
    if obj.is_toggled:
        return Outcome(False, f'{obj.object_id} is already on', obj.object_id)
    if obj.kind.openable and obj.is_open:
        return Outcome(False, f'{obj.object_id} is open: close it before turning it on',
                       obj.object_id)
    obj.is_toggled = True
    if obj.object_type == 'Microwave':
        _mark(ctx.scene, obj.object_id, 'is_heated')
    elif obj.object_type == 'Faucet' and obj.controls:
        _mark(ctx.scene, obj.controls, 'is_clean')
    if obj.controls and obj.object_type == 'StoveKnob':
        ctx.scene.get(obj.controls).is_toggled = True
    return Outcome(True, f'turned on {obj.object_id}', obj.object_id)


def toggle_off(ctx: Context, obj: SceneObject) -> Outcome:
    if not obj.is_toggled:
        return Outcome(False, f'{obj.object_id} is already off', obj.object_id)
    obj.is_toggled = False
    if obj.controls and obj.object_type == 'StoveKnob':
        ctx.scene.get(obj.controls).is_toggled = False
    return Outcome(True, f'turned off {obj.object_id}', obj.object_id)


def slice_object(ctx: Context, obj: SceneObject) -> Outcome:
    scene = ctx.scene
    table = scene.rules.sliced_into or SLICED_INTO
    piece_type, n = table.get(obj.object_type, SLICED_INTO[obj.object_type])
    for k, box in enumerate(_piece_boxes(obj.closed_bbox, n, piece_type)):
        built = block(FurnitureFrame(box.lo[0], box.lo[1], box.hi[0], box.hi[1], 0), box.lo[2],
                      box.size[2], object_type=piece_type)
        piece = SceneObject(f'{obj.object_id}|{piece_type}_{k}', piece_type, shape=built.shape,
                            parent=obj.parent, is_heated=obj.is_heated, is_cooled=obj.is_cooled,
                            is_clean=obj.is_clean, is_dirty=obj.is_dirty, is_sliced=True)
        scene.add(piece)
    scene.remove(obj.object_id)
    return Outcome(True, f'sliced {obj.object_id} into {n} {piece_type}', obj.object_id)


def _piece_boxes(b: Box, n: int, piece_type: str) -> list[Box]:
    """Split a box into n slabs along its longest horizontal axis (an egg cracks flat)."""
    if piece_type == 'EggCracked':
        return [Box.of(b.lo[0], b.lo[1], b.lo[2], b.hi[0], b.hi[1], b.lo[2] + 0.02)]
    axis = 0 if b.size[0] >= b.size[1] else 1
    step = b.size[axis] / n
    out = []
    for k in range(n):
        lo, hi = list(b.lo), list(b.hi)
        lo[axis] = b.lo[axis] + k * step + GAP / 2
        hi[axis] = b.lo[axis] + (k + 1) * step - GAP / 2
        out.append(Box(tuple(lo), tuple(hi)))  # type: ignore[arg-type]
    return out


# ---------------------------------------------------------------------------------------------
# Dispatch


def _precondition(ctx: Context, action: str) -> str:
    """Why the action cannot even look for a target ('' when it can)."""
    held = ctx.scene.get(ctx.held) if ctx.held else None
    if action == 'PickupObject' and held is not None:
        return f'already holding {held.object_id}: put it down first'
    if action == 'PutObject' and held is None:
        return 'not holding anything to put'
    if action == 'SliceObject' and (held is None or held.object_type not in KNIFE_TYPES):
        return 'slicing needs a Knife or ButterKnife in hand'
    return ''


EFFECTS: dict[str, Callable[[Context, SceneObject], Outcome]] = {
    'PickupObject': pickup, 'PutObject': put_object, 'OpenObject': open_object,
    'CloseObject': close_object, 'ToggleObjectOn': toggle_on, 'ToggleObjectOff': toggle_off,
    'SliceObject': slice_object,
}


def interact(ctx: Context, action: str, mask: np.ndarray) -> Outcome:
    """Run one interaction action with a valid, non-empty bool [H, W] mask."""
    why = _precondition(ctx, action)
    if why:
        return Outcome(False, why)
    target, why = choose_target(ctx, action, mask)
    if target is None:
        return Outcome(False, why)
    if action == 'PutObject':
        return put_object(ctx, target, mask)
    return EFFECTS[action](ctx, target)
