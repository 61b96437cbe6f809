"""Goal conditions of ALFRED's seven task types, counted as ALFRED's ``goal_conditions_met``.

A pure function of the task (type and :class:`~amslam_sim.benchmark.registry.PddlParams`), the
world state
(a :class:`~amslam_sim.world.scene.Scene`), the held object and, for ``look_at_obj_in_light``, which
objects the agent sees now. Success is ``met == total``.

| task type                          | conditions (total)                                       |
|------------------------------------|----------------------------------------------------------|
| pick_and_place_simple              | a target in a parent (1)                                 |
| pick_two_obj_and_place             | targets in the best single parent, capped at 2 (2)       |
| look_at_obj_in_light               | a target held; a lamp of the toggle type on and seen (2) |
| pick_clean_then_place_in_recep     | a target in a parent; a target cleaned; one both (3)     |
| pick_heat_then_place_in_recep      | same with heated (3)                                     |
| pick_cool_then_place_in_recep      | same with cooled (3)                                     |
| pick_and_place_with_movable_recep  | target in an mrecep; mrecep in a parent; both at once (3)|

``object_sliced``: the target is a slice (``AppleSliced``...); one more condition, "a slice of
the target exists" (for pick_two: the number of slices, capped at 2, out of 2 more).

Type names are ALFRED's. An object *matches* a name when its type is the name, when the name is
a sliceable type and the object one of its pieces (a slice of an apple is an apple, as ALFRED's
substring test on objectIds has it), or through the aliases ``Sink`` -> ``SinkBasin`` and
``Bathtub`` -> ``BathtubBasin``. As ALFRED, the target must be pickupable, parents and movable
receptacles receptacles, lamps toggleable.

*In* follows AI2-THOR's containment: an object is in its parent receptacle and, when that parent
is a movable receptacle (a bowl, a plate...), also in whatever holds the movable one (an apple in
a bowl on the table is on the table). Fixed parts do not pass containment on: an apple in the
microwave that stands on the counter is not on the counter.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import TYPE_CHECKING, NamedTuple

from amslam_common.objects import KINDS, SLICED_INTO
from amslam_common.vocabulary import TASK_TYPES
from amslam_sim.benchmark.registry import PddlParams, TaskSpec
from amslam_sim.world.scene import Scene, SceneObject

if TYPE_CHECKING:
    from amslam_sim.simulator import Simulator

ALIASES: dict[str, tuple[str, ...]] = {'Sink': ('SinkBasin',), 'Bathtub': ('BathtubBasin',)}
SLICE_OF: dict[str, str] = {piece: base for base, (piece, _n) in SLICED_INTO.items()}
BASE_TOTAL: dict[str, int] = {
    'pick_and_place_simple': 1, 'pick_two_obj_and_place': 2, 'look_at_obj_in_light': 2,
    'pick_clean_then_place_in_recep': 3, 'pick_heat_then_place_in_recep': 3,
    'pick_cool_then_place_in_recep': 3, 'pick_and_place_with_movable_recep': 3,
}
STATE_OF: dict[str, str] = {
    'pick_clean_then_place_in_recep': 'is_clean', 'pick_heat_then_place_in_recep': 'is_heated',
    'pick_cool_then_place_in_recep': 'is_cooled',
}


class GoalStatus(NamedTuple):
    """``(met, total)`` goal conditions; unpacks like a tuple."""

    met: int
    total: int

    @property
    def success(self) -> bool:
        return self.met == self.total

    @property
    def ratio(self) -> float:
        return self.met / self.total


SlicingTable = Mapping[str, tuple[str, int]]


def _slice_of(table: SlicingTable | None) -> Mapping[str, str]:
    return SLICE_OF if table is None else {piece: base for base, (piece, _n) in table.items()}


def slice_type(object_type: str, table: SlicingTable | None = None) -> str:
    """The piece type of a sliceable type (``Apple`` -> ``AppleSliced``, ``Egg`` ->
    ``EggCracked``; ``table``: a scene's slicing rules instead of the catalogue's); a name that
    already is a piece type is returned as is."""
    sliced_into = SLICED_INTO if table is None else table
    if object_type in _slice_of(table):
        return object_type
    if object_type in sliced_into:
        return sliced_into[object_type][0]
    return object_type + 'Sliced'


def target_type(pddl: PddlParams, table: SlicingTable | None = None) -> str:
    """The type the task's target must have: the object, or its slice when ``object_sliced``."""
    return slice_type(pddl.object_target, table) if pddl.object_sliced else pddl.object_target


def matches(object_type: str, name: str, table: SlicingTable | None = None) -> bool:
    """True when an object of ``object_type`` counts as a ``name`` (see the module docstring)."""
    if not name:
        return False
    if object_type == name or object_type in ALIASES.get(name, ()):
        return True
    return _slice_of(table).get(object_type) == name


def _has(obj: SceneObject, prop: str) -> bool:
    k = KINDS.get(obj.object_type)
    return bool(k is not None and getattr(k, prop))


def instances(scene: Scene, name: str, prop: str) -> list[SceneObject]:
    """Objects matching a type name whose kind has the property (``pickupable``, ...); slices
    follow the scene's slicing rules."""
    table = scene.rules.sliced_into
    return [o for o in scene.objects.values()
            if matches(o.object_type, name, table) and _has(o, prop)]


def containers(scene: Scene, obj: SceneObject) -> list[str]:
    """objectIds of what an object is in: its parent, and on up through movable receptacles."""
    out: list[str] = []
    current = obj
    while current.parent is not None and current.parent in scene.objects:
        parent = scene.objects[current.parent]
        out.append(parent.object_id)
        if not parent.kind.movable_receptacle:
            break
        current = parent
    return out


def is_in(scene: Scene, obj: SceneObject, receptacle_ids: Collection[str]) -> bool:
    return any(c in receptacle_ids for c in containers(scene, obj))


def _sliced_met(scene: Scene, targets: list[SceneObject], cap: int) -> int:
    piece_types = _slice_of(scene.rules.sliced_into)
    pieces = [o for o in targets if o.is_sliced or o.object_type in piece_types]
    return min(len(pieces), cap)


def goal_conditions(task_type: str, pddl: PddlParams, scene: Scene, held: str | None,
                    visible: Collection[str] | None = None) -> GoalStatus:
    """ALFRED's ``(met, total)`` for a task in the current state.

    ``held`` is the objectId in the agent's hand (or None). ``visible``: objectIds the agent sees
    within the visibility distance now (only ``look_at_obj_in_light`` uses it; None: visibility
    is not checked, a lamp that is on counts).
    """
    if task_type not in BASE_TOTAL:
        raise ValueError(f"unknown task type '{task_type}' (known: {', '.join(TASK_TYPES)})")
    total, met = BASE_TOTAL[task_type], 0
    targets = instances(scene, target_type(pddl, scene.rules.sliced_into), 'pickupable')
    if pddl.object_sliced:
        extra = 2 if task_type == 'pick_two_obj_and_place' else 1
        total += extra
        met += _sliced_met(scene, targets, extra)
    if task_type == 'pick_and_place_simple':
        met += _placed_simple(scene, targets, pddl.parent_target)
    elif task_type == 'pick_two_obj_and_place':
        met += _placed_two(scene, targets, pddl.parent_target)
    elif task_type == 'look_at_obj_in_light':
        met += _look_at(scene, targets, pddl.toggle_target, held, visible)
    elif task_type in STATE_OF:
        met += _state_then_place(scene, targets, pddl.parent_target, STATE_OF[task_type])
    else:
        met += _movable(scene, targets, pddl.mrecep_target, pddl.parent_target)
    return GoalStatus(met, total)


def _ids(objs: list[SceneObject]) -> set[str]:
    return {o.object_id for o in objs}


def _placed_simple(scene: Scene, targets: list[SceneObject], parent: str) -> int:
    parents = _ids(instances(scene, parent, 'receptacle'))
    return int(any(is_in(scene, t, parents) for t in targets))


def _placed_two(scene: Scene, targets: list[SceneObject], parent: str) -> int:
    best = 0
    for r in instances(scene, parent, 'receptacle'):
        best = max(best, sum(is_in(scene, t, (r.object_id,)) for t in targets))
    return min(best, 2)


def _look_at(scene: Scene, targets: list[SceneObject], toggle: str, held: str | None,
             visible: Collection[str] | None) -> int:
    met = int(held is not None and held in _ids(targets))
    lamps = instances(scene, toggle, 'toggleable')
    met += int(any(lamp.is_toggled and (visible is None or lamp.object_id in visible)
                   for lamp in lamps))
    return met


def _state_then_place(scene: Scene, targets: list[SceneObject], parent: str, state: str) -> int:
    parents = _ids(instances(scene, parent, 'receptacle'))
    in_place = {t.object_id for t in targets if is_in(scene, t, parents)}
    changed = {t.object_id for t in targets if getattr(t, state)}
    return int(bool(in_place)) + int(bool(changed)) + int(bool(in_place & changed))


def _movable(scene: Scene, targets: list[SceneObject], mrecep: str, parent: str) -> int:
    movables = instances(scene, mrecep, 'pickupable')
    parents = _ids(instances(scene, parent, 'receptacle'))
    holding = [m for m in movables if any(is_in(scene, t, (m.object_id,)) for t in targets)]
    placed = [m for m in movables if is_in(scene, m, parents)]
    both = [m for m in holding if m in placed]
    return int(bool(holding)) + int(bool(placed)) + int(bool(both))


def task_goal_conditions(task: TaskSpec, scene: Scene, held: str | None,
                         visible: Collection[str] | None = None) -> GoalStatus:
    """:func:`goal_conditions` of a :class:`~amslam_sim.benchmark.registry.TaskSpec`."""
    return goal_conditions(task.task_type, task.pddl, scene, held, visible)


def evaluate(sim: Simulator, task: TaskSpec) -> GoalStatus:
    """Goal conditions of a task in a simulator's current state (its held object; for look_at,
    the objects it sees within the visibility distance)."""
    visible = None
    if task.task_type == 'look_at_obj_in_light':
        visible = set(sim.visible_objects())
    return task_goal_conditions(task, sim.scene, sim.state.held_object, visible)
