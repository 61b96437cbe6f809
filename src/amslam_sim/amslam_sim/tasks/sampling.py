"""Sampling a task of a given type in a scene: PDDL parameters, instances and the plan.

Rules (ALFRED's, restated for the project's object set):

- The target is a pickupable type present in the scene (never a slice type: a sliced task names
  the whole object and sets ``object_sliced``); a sliced task needs a sliceable target (Apple,
  Bread, Lettuce, Potato, Tomato) and a Knife or ButterKnife.
- The parent is a receptacle type present in the scene that accepts the target (the slice, for
  sliced tasks); it is not the task's appliance (a heated apple is not put back into the
  microwave) nor a movable receptacle. pick_two needs two instances of the target (or one
  sliceable object: its slices are the two). look_at needs a DeskLamp or FloorLamp (every lamp
  of that type is switched off in the task's start state). clean / heat / cool need a SinkBasin
  with a Faucet / a Microwave / a Fridge that accepts the target. The movable receptacle accepts
  the target and the parent accepts it.
- No goal condition holds at the start (the task is not already done, not even in part).

Whether the expert can do it is checked by running it (:mod:`amslam_sim.tasks.provider`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from amslam_common.objects import KNIFE_TYPES, LAMP_TYPES, MOVABLE_RECEPTACLES, SLICED_INTO, kind
from amslam_sim.actions.interaction import Context, open_object
from amslam_sim.actions.interaction_pose import PoseProbe, visible_poses
from amslam_sim.actions.pathfinding import distances
from amslam_sim.actions.placement import find_placement
from amslam_sim.benchmark.goals import SLICE_OF, goal_conditions, instances, is_in, slice_type
from amslam_sim.benchmark.registry import PddlParams
from amslam_sim.benchmark.subgoals import APPLIANCE_TYPE, PlanStep, task_plan
from amslam_sim.render.renderer import CameraConfig
from amslam_sim.simulator import SimConfig
from amslam_sim.world import navigation
from amslam_sim.world.catalogue import accepts
from amslam_sim.world.geometry import Box, Vec3
from amslam_sim.world.scene import Scene, SceneObject
from amslam_sim.world.shapes import GAP

SLICEABLE_TARGETS: tuple[str, ...] = tuple(t for t in SLICED_INTO if t != 'Egg')
SLICE_PIECES: frozenset[str] = frozenset(SLICE_OF)
# Chance that a task of a type is sliced when it can be (ALFRED: heat 38%, cool 28%, movable 16%,
# clean 10%, simple 3%, pick_two 2%; a bit more here for the rare ones).
SLICED_P: dict[str, float] = {
    'pick_and_place_simple': 0.1, 'pick_two_obj_and_place': 0.1, 'look_at_obj_in_light': 0.0,
    'pick_clean_then_place_in_recep': 0.15, 'pick_heat_then_place_in_recep': 0.35,
    'pick_cool_then_place_in_recep': 0.3, 'pick_and_place_with_movable_recep': 0.15,
}
# Receptacles that make odd final places (appliances that act, fixtures for one thing).
NOT_A_PARENT: frozenset[str] = frozenset({'Toaster', 'CoffeeMachine', 'StoveBurner',
                                          'HandTowelHolder', 'TowelHolder',
                                          'ToiletPaperHanger', *MOVABLE_RECEPTACLES})


@dataclass
class TaskDraft:
    """A sampled task before the expert has tried it."""

    task_type: str
    pddl: PddlParams
    ids: dict[str, str]
    plan: list[PlanStep]
    scene_changes: dict[str, dict[str, bool]] = field(default_factory=dict)


MAX_DRAFTS = 8


def _present(scene: Scene) -> list[SceneObject]:
    return [o for o in scene.objects.values() if not o.is_picked_up]


def _instances(scene: Scene, object_type: str) -> list[SceneObject]:
    return [o for o in _present(scene) if o.object_type == object_type]


def _types(objs: list[SceneObject]) -> list[str]:
    return sorted({o.object_type for o in objs})


def _pick(rng: np.random.Generator, items: list[Any]) -> Any:
    return items[int(rng.integers(len(items)))]


def _shuffled(rng: np.random.Generator, items: list[Any]) -> list[Any]:
    return [items[k] for k in rng.permutation(len(items))]


def _parents(scene: Scene, held_type: str, exclude: set[str]) -> list[str]:
    """Receptacle types present that accept a type and make a final place."""
    return [t for t in _types([o for o in _present(scene) if o.kind.receptacle])
            if accepts(t, held_type) and t not in exclude and t not in NOT_A_PARENT]


def _knife(scene: Scene, rng: np.random.Generator) -> SceneObject | None:
    knives = [o for t in KNIFE_TYPES for o in _instances(scene, t)]
    return _pick(rng, knives) if knives else None


def _knife_drop(scene: Scene, target: SceneObject, knife: SceneObject) -> tuple[str, bool]:
    """Where the knife goes after slicing: the target's receptacle when it takes knives, else
    the nearest open-topped fixed receptacle that does."""
    parent = scene.objects.get(target.parent) if target.parent else None
    if parent is not None and accepts(parent.object_type, knife.object_type) \
            and not parent.kind.openable:
        return parent.object_id, True
    c = target.bbox.centre
    options = [o for o in _present(scene) if o.kind.receptacle and not o.kind.openable
               and not o.kind.movable_receptacle and accepts(o.object_type, knife.object_type)
               and o.object_type not in NOT_A_PARENT]
    if not options:
        return '', False
    best = min(options, key=lambda o: o.bbox.distance_to_point(c))
    return best.object_id, False


def _target_types(scene: Scene, need: str | None = None) -> list[str]:
    """Pickupable types present (not slices), optionally with a catalogue property."""
    out = []
    for t in _types([o for o in _present(scene) if o.kind.pickupable]):
        if t in SLICE_PIECES or (need is not None and not getattr(kind(t), need)):
            continue
        out.append(t)
    return out


def _already_in(scene: Scene, object_type: str, parent_type: str) -> bool:
    parents = {o.object_id for o in instances(scene, parent_type, 'receptacle')}
    return any(is_in(scene, o, parents) for o in instances(scene, object_type, 'pickupable'))


# ---------------------------------------------------------------------------------------------
# Feasibility: room on the receptacles, and every instance visible from some reachable pose.


def piece_size(obj: SceneObject) -> Vec3:
    """Size of one piece of a sliceable object (slabs along its longest horizontal side)."""
    piece_type, n = SLICED_INTO[obj.object_type]
    sx, sy, sz = obj.closed_bbox.size
    if piece_type == 'EggCracked':
        return sx, sy, 0.02
    if sx >= sy:
        return sx / n - GAP, sy, sz
    return sx, sy / n - GAP, sz


def fits(scene: Scene, receptacle_id: str, sizes: list[Vec3], turn: bool = True) -> bool:
    """Would objects of these sizes all find room on the receptacle, one after the other (as
    PutObject places them)?"""
    probe = scene.copy()
    recep = probe.get(receptacle_id)
    for k, size in enumerate(sizes):
        spot = find_placement(probe, recep, size, turn=turn, lie_down=True)
        if spot is None:
            return False
        x0, y0, x1, y1 = spot.footprint
        box = Box.of(x0, y0, spot.z, x1, y1, spot.z + spot.size[2])
        probe.objects[f'_fit_probe_{k}'] = SceneObject(f'_fit_probe_{k}', 'Apple', shape=[box],
                                                       parent=receptacle_id)
    return True


def _room_for(scene: Scene, task_type: str, ids: dict[str, str], sliced: bool) -> bool:
    """Every PutObject of the task has room (the knife's drop is left to the expert)."""
    obj = scene.get(ids['obj'])
    size = piece_size(obj) if sliced else obj.closed_bbox.size
    turn = sliced or not scene.children(obj.object_id)
    if task_type == 'pick_two_obj_and_place':
        second = size if sliced else scene.get(ids['obj2']).closed_bbox.size
        return fits(scene, ids['parent'], [size, second], turn)
    if task_type == 'look_at_obj_in_light':
        return True
    if task_type == 'pick_and_place_with_movable_recep':
        m = scene.get(ids['mrecep'])
        return fits(scene, m.object_id, [size], turn) and fits(
            scene, ids['parent'], [m.closed_bbox.size], False)
    if 'appliance' in ids and not fits(scene, ids['appliance'], [size], turn):
        return False
    return fits(scene, ids['parent'], [size], turn)


class Visibility:
    """Can an object be seen, once what hides it is open, from a cell reachable from the start?
    (A probe render per candidate pose, as the expert's pose search; cached per object.)"""

    def __init__(self, scene: Scene, camera: CameraConfig | None = None) -> None:
        self.scene = scene
        self.probe = PoseProbe(camera or CameraConfig())
        self.reach = SimConfig().visibility_distance_m
        self._known: dict[str, bool] = {}

    def __call__(self, object_id: str) -> bool:
        if object_id not in self._known:
            self._known[object_id] = self._check(object_id)
        return self._known[object_id]

    def _check(self, object_id: str) -> bool:
        scene = self.scene.copy()
        far = Context(scene, None, (-1e3, -1e3), None, self.reach)  # type: ignore[arg-type]
        for anc in reversed(scene.ancestors(object_id)):  # outermost first
            if anc.kind.openable and not anc.is_open:
                if not self._seen(scene, anc):  # it must be opened from somewhere
                    return False
                open_object(far, anc)
        return self._seen(scene, scene.get(object_id))

    def _seen(self, scene: Scene, obj: SceneObject) -> bool:
        s = scene.agent_start
        field = distances(navigation.navigable(scene), scene.origin,
                          (s.i, s.j, s.rotation_deg))
        cand = next(iter(visible_poses(scene, self.probe, obj, field, s.horizon_deg,
                                       self.reach, obj.kind.openable, max_renders=120)), None)
        return cand is not None


def feasible(scene: Scene, draft: TaskDraft, visibility: Visibility) -> bool:
    """Room for every put, and every instance of the plan can be seen from somewhere."""
    if not _room_for(scene, draft.task_type, draft.ids, draft.pddl.object_sliced):
        return False
    return all(visibility(oid) for key, oid in draft.ids.items() if key != 'faucet')


# ---------------------------------------------------------------------------------------------
# Samplers: each yields candidate drafts of its type, most varied first.


def sample(scene: Scene, task_type: str, rng: np.random.Generator,
           visibility: Visibility | None = None, sliced: bool | None = None,
           counts: dict[str, int] | None = None) -> TaskDraft | None:
    """A feasible task of the type in the scene whose goal conditions are all unmet, or None.

    ``sliced``: None draws the sliced variant with :data:`SLICED_P` (falling back to the whole
    object); True / False asks for that variant only. ``counts`` (optional) tallies the drafts
    and why they were dropped: ``drafts``, ``goal_met_at_start``, ``no_room``, ``not_visible``.
    """
    counts = {} if counts is None else counts
    visibility = visibility or Visibility(scene)
    if sliced is None:
        sliceable = [t for t in SLICEABLE_TARGETS if _instances(scene, t)]
        draw = bool(sliceable and _knife(scene, rng) is not None
                    and rng.random() < SLICED_P[task_type])
        variants: tuple[bool, ...] = (True, False) if draw else (False,)
    else:
        variants = (sliced,)
    tries = 0
    for with_slices in variants:
        for draft in SAMPLERS[task_type](scene, rng, with_slices):
            tries += 1
            if tries > MAX_DRAFTS:
                return None
            counts['drafts'] = counts.get('drafts', 0) + 1
            why = _rejection(scene, draft, visibility)
            if not why:
                return draft
            counts[why] = counts.get(why, 0) + 1
    return None


def _rejection(scene: Scene, draft: TaskDraft, visibility: Visibility) -> str:
    if not _unmet(scene, draft):
        return 'goal_met_at_start'
    if not _room_for(scene, draft.task_type, draft.ids, draft.pddl.object_sliced):
        return 'no_room'
    if not all(visibility(oid) for key, oid in draft.ids.items() if key != 'faucet'):
        return 'not_visible'
    return ''


def _unmet(scene: Scene, draft: TaskDraft) -> bool:
    probe = scene.copy()
    for oid, states in draft.scene_changes.items():
        for name, value in states.items():
            setattr(probe.get(oid), name, value)
    met, _ = goal_conditions(draft.task_type, draft.pddl, probe, None, visible=None)
    return met == 0


def _draft(task_type: str, scene: Scene, rng: np.random.Generator, sliced: bool,
           obj: SceneObject, ids: dict[str, str], pddl: PddlParams,
           changes: dict[str, dict[str, bool]] | None = None) -> TaskDraft | None:
    ids['obj'] = obj.object_id
    drop, here = '', False
    if sliced:
        knife = _knife(scene, rng)
        if knife is None:
            return None
        drop, here = _knife_drop(scene, obj, knife)
        if not drop:
            return None
        ids['knife'] = knife.object_id
    return TaskDraft(task_type, pddl, ids, task_plan(task_type, ids, sliced, drop, here),
                     changes or {})


Drafts = Iterator[TaskDraft]


def _simple(scene: Scene, rng: np.random.Generator, sliced: bool) -> Drafts:
    types = SLICEABLE_TARGETS if sliced else _target_types(scene)
    for t in _shuffled(rng, [t for t in types if _instances(scene, t)]):
        held = slice_type(t) if sliced else t
        for p in _shuffled(rng, [p for p in _parents(scene, held, set())
                                 if not _already_in(scene, t, p)])[:2]:
            draft = _draft('pick_and_place_simple', scene, rng, sliced,
                           _pick(rng, _instances(scene, t)),
                           {'parent': _pick(rng, _instances(scene, p)).object_id},
                           PddlParams(t, parent_target=p, object_sliced=sliced))
            if draft is not None:
                yield draft


def _two(scene: Scene, rng: np.random.Generator, sliced: bool) -> Drafts:
    types = SLICEABLE_TARGETS if sliced else _target_types(scene)
    types = [t for t in types if len(_instances(scene, t)) >= (1 if sliced else 2)]
    for t in _shuffled(rng, types):
        held = slice_type(t) if sliced else t
        for p in _shuffled(rng, [p for p in _parents(scene, held, set())
                                 if not _already_in(scene, t, p)])[:2]:
            objs = _shuffled(rng, _instances(scene, t))
            ids = {'parent': _pick(rng, _instances(scene, p)).object_id}
            if not sliced:
                ids['obj2'] = objs[1].object_id
            draft = _draft('pick_two_obj_and_place', scene, rng, sliced, objs[0], ids,
                           PddlParams(t, parent_target=p, object_sliced=sliced))
            if draft is not None:
                yield draft


def _look(scene: Scene, rng: np.random.Generator, sliced: bool) -> Drafts:
    del sliced  # ALFRED has no sliced look_at tasks
    lamps = [t for t in LAMP_TYPES if _instances(scene, t)]
    for t in _shuffled(rng, _target_types(scene)):
        if not lamps:
            return
        lamp_type = _pick(rng, lamps)
        changes = {o.object_id: {'is_toggled': False} for o in _instances(scene, lamp_type)}
        draft = _draft('look_at_obj_in_light', scene, rng, False,
                       _pick(rng, _instances(scene, t)),
                       {'lamp': _pick(rng, _instances(scene, lamp_type)).object_id},
                       PddlParams(t, toggle_target=lamp_type), changes)
        if draft is not None:
            yield draft


def _appliance(task_type: str) -> Callable[[Scene, np.random.Generator, bool], Drafts]:
    appliance_type = APPLIANCE_TYPE[task_type]
    need = {'SinkBasin': 'cleanable', 'Microwave': 'heatable', 'Fridge': 'coolable'}[
        appliance_type]

    def drafts(scene: Scene, rng: np.random.Generator, sliced: bool) -> Drafts:
        appliances = _instances(scene, appliance_type)
        faucets = {o.controls: o.object_id for o in _present(scene) if o.controls}
        if appliance_type == 'SinkBasin':
            appliances = [a for a in appliances if a.object_id in faucets]
        if not appliances:
            return
        types = SLICEABLE_TARGETS if sliced else _target_types(scene, need)
        for t in _shuffled(rng, [t for t in types if _instances(scene, t)]):
            held = slice_type(t) if sliced else t
            if not accepts(appliance_type, held) or not getattr(kind(held), need):
                continue
            for p in _shuffled(rng, [p for p in _parents(scene, held, {appliance_type})
                                     if not _already_in(scene, t, p)])[:2]:
                app = _pick(rng, appliances)
                ids = {'parent': _pick(rng, _instances(scene, p)).object_id,
                       'appliance': app.object_id}
                if appliance_type == 'SinkBasin':
                    ids['faucet'] = faucets[app.object_id]
                draft = _draft(task_type, scene, rng, sliced, _pick(rng, _instances(scene, t)),
                               ids, PddlParams(t, parent_target=p, object_sliced=sliced))
                if draft is not None:
                    yield draft

    return drafts


def _movable(scene: Scene, rng: np.random.Generator, sliced: bool) -> Drafts:
    for m in _shuffled(rng, [m for m in MOVABLE_RECEPTACLES if _instances(scene, m)]):
        types = SLICEABLE_TARGETS if sliced else _target_types(scene)
        types = [t for t in types if _instances(scene, t) and t not in MOVABLE_RECEPTACLES
                 and accepts(m, slice_type(t) if sliced else t) and not _already_in(scene, t, m)]
        parents = [p for p in _parents(scene, m, set()) if not _already_in(scene, m, p)]
        if not types or not parents:
            continue
        for t in _shuffled(rng, types)[:3]:
            p = _pick(rng, parents)
            mrecep = _pick(rng, _instances(scene, m))
            obj = _pick(rng, _instances(scene, t))
            if obj.parent == mrecep.object_id or mrecep.object_id in {
                    a.object_id for a in scene.ancestors(obj.object_id)}:
                continue
            ids = {'parent': _pick(rng, _instances(scene, p)).object_id,
                   'mrecep': mrecep.object_id}
            draft = _draft('pick_and_place_with_movable_recep', scene, rng, sliced, obj, ids,
                           PddlParams(t, parent_target=p, mrecep_target=m,
                                      object_sliced=sliced))
            if draft is not None:
                yield draft


SAMPLERS = {
    'pick_and_place_simple': _simple,
    'pick_two_obj_and_place': _two,
    'look_at_obj_in_light': _look,
    'pick_clean_then_place_in_recep': _appliance('pick_clean_then_place_in_recep'),
    'pick_heat_then_place_in_recep': _appliance('pick_heat_then_place_in_recep'),
    'pick_cool_then_place_in_recep': _appliance('pick_cool_then_place_in_recep'),
    'pick_and_place_with_movable_recep': _movable,
}
