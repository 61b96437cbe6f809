"""Spatial facts for instructions, from the expert's path and the scene.

- :func:`route`: the navigation actions of a subgoal compressed into turns and straight runs
  (``[('turn', 'left'), ('walk', 7), ('turn', 'right'), ('walk', 2)]``); looks are dropped.
- :func:`bearing`: where a point lies from a pose: ahead, left, right or behind.
- :func:`landmark`: a salient object near a target (the window by the counter, the fridge next
  to it), for "the counter by the window".
- :func:`neighbour`: an object beside a small object on the same receptacle and the side it is
  on as the agent sees it ("the apple to the left of the bread").

Poses are :class:`~amslam_sim.world.scene.Pose` (cell, rotation clockwise from north); world metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from amslam_sim.world.geometry import GRID_M, heading
from amslam_sim.world.scene import Pose, Scene, SceneObject

LANDMARK_TYPES: tuple[str, ...] = (
    'Window', 'Door', 'Fridge', 'SinkBasin', 'StoveBurner', 'Microwave', 'CoffeeMachine',
    'Toaster', 'Sofa', 'Bed', 'Television', 'Toilet', 'BathtubBasin', 'DiningTable',
    'GarbageCan', 'Shelf', 'Dresser', 'Desk', 'FloorLamp', 'Painting', 'Mirror', 'ArmChair',
    'HousePlant', 'SideTable', 'CoffeeTable', 'Safe', 'LaundryHamper', 'Cart',
)
LANDMARK_RADIUS_M = 1.0
NEIGHBOUR_RADIUS_M = 0.45

Step = tuple[str, object]


def route(actions: Sequence[str]) -> list[Step]:
    """Turns (``('turn', 'left' | 'right' | 'around')``) and runs (``('walk', cells)``)."""
    out: list[Step] = []
    turn = 0
    for a in actions:
        if a in ('RotateLeft', 'RotateRight'):
            turn += -1 if a == 'RotateLeft' else 1
            continue
        if a != 'MoveAhead':
            continue
        if turn % 4:
            out.append(('turn', {1: 'right', 2: 'around', 3: 'left'}[turn % 4]))
        turn = 0
        if out and out[-1][0] == 'walk':
            out[-1] = ('walk', int(out[-1][1]) + 1)  # type: ignore[call-overload]
        else:
            out.append(('walk', 1))
    if turn % 4:
        out.append(('turn', {1: 'right', 2: 'around', 3: 'left'}[turn % 4]))
    return out


def relative(pose: Pose, x: float, y: float) -> tuple[float, float]:
    """(forward, right) metres of a world point from a pose."""
    dx, dy = x - pose.i * GRID_M, y - pose.j * GRID_M
    fx, fy = heading(pose.rotation_deg)
    return dx * fx + dy * fy, dx * fy - dy * fx


def bearing(pose: Pose, x: float, y: float) -> str:
    """'ahead', 'left', 'right' or 'behind' (45 degree sectors around the four directions)."""
    fwd, right = relative(pose, x, y)
    angle = math.degrees(math.atan2(right, fwd))
    if -45 <= angle <= 45:
        return 'ahead'
    if 45 < angle < 135:
        return 'right'
    if -135 < angle < -45:
        return 'left'
    return 'behind'


def _footprint_gap(a: SceneObject, b: SceneObject) -> float:
    ba, bb = a.closed_bbox, b.closed_bbox
    dx = max(ba.lo[0] - bb.hi[0], bb.lo[0] - ba.hi[0], 0.0)
    dy = max(ba.lo[1] - bb.hi[1], bb.lo[1] - ba.hi[1], 0.0)
    return math.hypot(dx, dy)


def landmark(scene: Scene, target: SceneObject, avoid: Sequence[str] = ()) -> SceneObject | None:
    """The nearest landmark object of another type within a metre of the target's footprint
    (not the target's own parent or children)."""
    skip = {target.object_type, *avoid}
    related = {target.parent, *(c.object_id for c in scene.children(target.object_id))}
    best: tuple[float, SceneObject] | None = None
    for obj in scene.objects.values():
        if obj.object_type not in LANDMARK_TYPES or obj.object_type in skip \
                or obj.object_id in related or obj.object_id == target.object_id:
            continue
        gap = _footprint_gap(target, obj)
        if gap <= LANDMARK_RADIUS_M and (best is None or gap < best[0]):
            best = (gap, obj)
    return None if best is None else best[1]


def neighbour(scene: Scene, target: SceneObject, pose: Pose,
              at: tuple[float, float, float] | None = None,
              parent: str | None = None) -> tuple[str, SceneObject] | None:
    """(relation, object) for another small object on the same receptacle near the target:
    relation 'left of' / 'right of' (the target is to that side of it, seen from the pose),
    'in front of' / 'behind'."""
    parent = parent if parent is not None else target.parent
    if parent is None:
        return None
    cx, cy = (at[0], at[1]) if at is not None else target.bbox.centre[:2]
    best: tuple[float, SceneObject] | None = None
    for obj in scene.children(parent):
        if obj.object_id == target.object_id or obj.object_type == target.object_type \
                or obj.is_picked_up or obj.kind.is_large:
            continue
        ox, oy = obj.bbox.centre[:2]
        d = math.hypot(ox - cx, oy - cy)
        if d <= NEIGHBOUR_RADIUS_M and (best is None or d < best[0]):
            best = (d, obj)
    if best is None:
        return None
    other = best[1]
    tf, tr = relative(pose, cx, cy)
    of, orr = relative(pose, *other.bbox.centre[:2])
    if abs(tr - orr) >= abs(tf - of):
        return ('left of' if tr < orr else 'right of'), other
    return ('behind' if tf > of else 'in front of'), other


def run_length_words(cells: int) -> str:
    """How far a straight run is, in an annotator's words."""
    if cells <= 2:
        return 'short'
    if cells <= 5:
        return 'few'
    if cells <= 12:
        return 'medium'
    return 'long'
