"""Training labels for the subgoal parser and the target object parser, read from ALFRED's plans.

Alignment: annotation ``high_descs[i]`` describes ``plan.high_pddl[i]``. The plans end with a
``NoOp`` in most trajectories and without one in some; an annotation whose number of
instructions differs from the number of non-NoOp subgoals (21 of 21,025 in ALFRED's train) is
skipped, as its alignment is unknown.

Subgoal labels: the type of ``high_pddl[i]`` (one of ``SUBGOAL_TYPES``) and whether it is
``GotoLocation``.

Navigation-target labels, for a ``GotoLocation`` at ``i`` (from the next subgoal ``n = i + 1``,
which is never another GotoLocation in ALFRED; object types are the first element of
``coordinateObjectId`` / ``coordinateReceptacleObjectId``):

=============  =====================================  ===========================================
next subgoal   target                                 container
=============  =====================================  ===========================================
PickupObject   the picked object                      its ``coordinateReceptacleObjectId`` type,
                                                      ``None`` when the plan gives none (objects
                                                      on the floor, ~5% of pickups)
PutObject      the receptacle put into                ``None`` for fixed receptacles; for a
                                                      movable one (Bowl, Plate, Pot, Pan, Mug,
                                                      Cup, Box) where it stands (see below)
Heat/Cool/     the appliance (Microwave / Fridge /    ``None``
CleanObject    SinkBasin, ``coordinateReceptacle..``)
ToggleObject   the toggled object (DeskLamp,          where it stands if the plan says so (it
               FloorLamp)                             never does in ALFRED: ``None``)
SliceObject    the sliced object                      where it stands (see below)
=============  =====================================  ===========================================

"Where an object stands" at subgoal ``n`` (``receptacle_at``) is read from the plan itself: the
receptacle of the latest earlier ``PutObject`` of that instance when it was put down before,
else the receptacle of the first later ``PickupObject`` of the instance or of its slices (slices
lie where the object was cut), else ``None``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import asdict, dataclass
from typing import Any

SUBGOAL_TYPES: tuple[str, ...] = (
    'GotoLocation', 'PickupObject', 'PutObject', 'CoolObject', 'HeatObject', 'CleanObject',
    'SliceObject', 'ToggleObject',
)
NAVIGATION = 'GotoLocation'
NO_CONTAINER = 'None'
MOVABLE_RECEPTACLES: frozenset[str] = frozenset(
    {'Bowl', 'Box', 'Cup', 'Mug', 'Pan', 'Plate', 'Pot'})

Trajectory = Mapping[str, Any]
Subgoal = dict[str, Any]
Locator = Callable[[str], str | None]  # objectId -> type of what it stands on at the start


@dataclass(frozen=True)
class TargetRules:
    """Which of the container rules apply (the defaults are the shipped labels).

    ``spatial_containers``: a pickup (or a slice) whose plan names no receptacle gets the one the
    object stands on by the spatial rule of :mod:`.alfred_spatial` instead of ``None``.
    ``movable_receptacle_containers``: a PutObject into a movable receptacle (Bowl, Plate, ...)
    gets where that receptacle stands as its container (the first shipped labels), instead of the
    brief's "PutObject: no container".
    """

    spatial_containers: bool = True
    movable_receptacle_containers: bool = False

    def to_dict(self) -> dict[str, bool]:
        return asdict(self)


DEFAULT_RULES = TargetRules()
FIRST_RULES = TargetRules(spatial_containers=False, movable_receptacle_containers=True)
LABEL_RULES: dict[str, TargetRules] = {'shipped': DEFAULT_RULES, 'first': FIRST_RULES}


def rules_of(sidecar: dict[str, Any]) -> TargetRules:
    """The label rules a target-parser checkpoint was trained with (sidecar ``label_rules``;
    checkpoints without that key were trained with :data:`FIRST_RULES`)."""
    recorded = sidecar.get('label_rules')
    return TargetRules(**recorded) if recorded is not None else FIRST_RULES


@dataclass(frozen=True)
class SubgoalExample:
    """One instruction with the type of its subgoal."""

    text: str
    subgoal_type: str
    trajectory: str  # task_id
    annotation: int
    index: int

    @property
    def is_navigation(self) -> bool:
        return self.subgoal_type == NAVIGATION


@dataclass(frozen=True)
class TargetExample:
    """A navigation instruction, the next one, and where the navigation has to lead."""

    text: str
    next_text: str
    target: str
    container: str
    next_subgoal_type: str
    trajectory: str
    annotation: int
    index: int


def _action(subgoal: Subgoal) -> str:
    return subgoal['discrete_action']['action']


def _type_of(field: Any) -> str | None:
    """Object type from a ``coordinate*ObjectId`` field ``[Type, [bounds]]``."""
    if isinstance(field, list | tuple) and field and isinstance(field[0], str):
        return field[0]
    return None


def subgoals(traj: Trajectory) -> list[Subgoal]:
    """The plan's subgoals without the final NoOp."""
    return [s for s in traj['plan']['high_pddl'] if _action(s) != 'NoOp']


def _same_instance(object_id: str, instance: str) -> bool:
    return object_id == instance or object_id.startswith(instance + '|')


def receptacle_at(plan: list[Subgoal], instance: str, n: int, where: Locator | None = None) -> str:
    """Type of the receptacle that object ``instance`` stands in at subgoal ``n`` (or 'None').

    ``where`` (objectId -> receptacle type or None) answers for an object the plan has not moved
    when the plan itself names no receptacle for it.
    """
    for subgoal in reversed(plan[:n]):
        pa = subgoal['planner_action']
        if not _same_instance(pa.get('objectId', ''), instance):
            continue
        if _action(subgoal) == 'PutObject':
            return _type_of(pa.get('coordinateReceptacleObjectId')) or NO_CONTAINER
        if _action(subgoal) == 'PickupObject':
            break  # it was held since then; look at where it is picked up next
    moved = any(_same_instance(s['planner_action'].get('objectId', ''), instance)
                and _action(s) in ('PickupObject', 'PutObject') for s in plan[:n])
    for subgoal in plan[n:]:
        pa = subgoal['planner_action']
        if _action(subgoal) == 'PickupObject' and _same_instance(pa.get('objectId', ''), instance):
            rec = _type_of(pa.get('coordinateReceptacleObjectId'))
            if rec is None and where is not None and not moved:
                rec = where(instance)
            return rec or NO_CONTAINER
    if where is not None and not moved:
        return where(instance) or NO_CONTAINER
    return NO_CONTAINER


def navigation_target(plan: list[Subgoal], i: int, rules: TargetRules = DEFAULT_RULES,
                      where: Locator | None = None) -> tuple[str, str]:
    """(target, container) for the GotoLocation ``plan[i]``, from the subgoal after it.

    ``where`` is used by ``rules.spatial_containers`` (see :func:`.alfred_spatial.locator`);
    without it that rule does nothing.
    """
    if _action(plan[i]) != NAVIGATION:
        raise ValueError(f'subgoal {i} is {_action(plan[i])}, not {NAVIGATION}')
    if i + 1 >= len(plan):
        raise ValueError(f'subgoal {i} is the last one: no next subgoal to name a target')
    where = where if rules.spatial_containers else None
    nxt = plan[i + 1]
    action = _action(nxt)
    pa = nxt['planner_action']
    obj = _type_of(pa.get('coordinateObjectId'))
    rec = _type_of(pa.get('coordinateReceptacleObjectId'))
    if action == 'PickupObject':
        if rec is None and where is not None:
            return _need(obj, nxt), receptacle_at(plan, pa['objectId'], i + 1, where)
        return _need(obj, nxt), rec or NO_CONTAINER
    if action == 'PutObject':
        target = _need(rec, nxt)
        if rules.movable_receptacle_containers and target in MOVABLE_RECEPTACLES:
            return target, receptacle_at(plan, pa['receptacleObjectId'], i + 1, where)
        return target, NO_CONTAINER
    if action in ('HeatObject', 'CoolObject', 'CleanObject'):
        return _need(rec, nxt), NO_CONTAINER
    if action == 'ToggleObject':
        target = _need(obj, nxt)
        return target, rec if rec and rec != target else NO_CONTAINER
    if action == 'SliceObject':
        return _need(obj, nxt), receptacle_at(plan, pa['objectId'], i + 1, where)
    raise ValueError(f'no target rule for a GotoLocation followed by {action}')


def _need(name: str | None, subgoal: Subgoal) -> str:
    if name is None:
        raise ValueError(f'subgoal {subgoal["discrete_action"]} names no object type')
    return name


def aligned_annotations(traj: Trajectory) -> Iterator[tuple[int, list[str]]]:
    """(annotation index, high_descs) for annotations aligned with the plan."""
    n = len(subgoals(traj))
    for k, ann in enumerate(traj['turk_annotations']['anns']):
        descs = ann.get('high_descs', [])
        if len(descs) == n and all(isinstance(d, str) for d in descs):
            yield k, descs


def subgoal_examples(trajs: Iterable[Trajectory]) -> list[SubgoalExample]:
    """Every aligned instruction of the trajectories with its subgoal type."""
    out: list[SubgoalExample] = []
    for traj in trajs:
        plan = subgoals(traj)
        for k, descs in aligned_annotations(traj):
            for i, (text, subgoal) in enumerate(zip(descs, plan, strict=True)):
                out.append(SubgoalExample(text, _action(subgoal), traj['task_id'], k, i))
    return out


def target_examples(trajs: Iterable[Trajectory], rules: TargetRules = DEFAULT_RULES,
                    directory: str | None = None) -> list[TargetExample]:
    """Every aligned GotoLocation instruction with the next one and its target and container.

    ``directory``: the ALFRED data directory whose layouts the spatial rule reads (default: the
    one :mod:`amslam_sim.alfred.data` finds).
    """
    from .alfred_spatial import locator  # reads the floor plans' receptacles (the data directory)

    out: list[TargetExample] = []
    for traj in trajs:
        plan = subgoals(traj)
        where = locator(traj, directory) if rules.spatial_containers else None
        labels = {i: navigation_target(plan, i, rules, where) for i, s in enumerate(plan[:-1])
                  if _action(s) == NAVIGATION}
        for k, descs in aligned_annotations(traj):
            for i, (target, container) in labels.items():
                out.append(TargetExample(descs[i], descs[i + 1], target, container,
                                         _action(plan[i + 1]), traj['task_id'], k, i))
    return out
