"""A :class:`~amslam_sim.benchmark.registry.TaskSpec` from one ALFRED (trajectory, annotation) pair.

- ``goal_text`` / ``instructions``: the annotation's ``task_desc`` and ``high_descs`` (one per
  subgoal: ``plan.high_pddl`` without its final NoOp).
- ``subgoals``: the expert's high-level subgoals, with target / container / receptacle named the
  way the procedural expert names them (:mod:`amslam_sim.expert.demonstrations`): PickupObject and
  SliceObject
  target the object, ``container`` is the receptacle it is taken from; PutObject, HeatObject,
  CoolObject and CleanObject target the held object and put it into ``receptacle``; a
  GotoLocation targets what the next subgoal acts on (its object for a pickup / slice / toggle,
  its receptacle otherwise; for a put into a movable receptacle, ``container`` is where that
  receptacle stands).
- ``expert_actions``: ``plan.low_actions`` (action, the objectId its mask aims at: the
  receptacle for PutObject, and the subgoal index). L* = ``len(plan.low_actions)``.
- ``pddl``: ``pddl_params``; ``task_id``: ALFRED's ``task_id`` and the annotation index,
  ``<task_id>/<annotation>``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from amslam_sim.alfred import data as alfred_data
from amslam_sim.alfred.coords import interaction_target, object_type
from amslam_sim.benchmark.registry import ExpertAction, PddlParams, SubgoalSpec, TaskSpec
from amslam_sim.world.scene import Scene

GOTO = 'GotoLocation'
_INTO = {'HeatObject': 'Microwave', 'CoolObject': 'Fridge', 'CleanObject': 'SinkBasin'}


@lru_cache(maxsize=4)
def type_names(directory: str | None = None) -> dict[str, str]:
    """Lower-case ALFRED object name -> its CamelCase type (``constants.json`` OBJECTS)."""
    names = {n.lower(): n for n in alfred_data.constants(directory)['OBJECTS']}
    names.setdefault('sinkbasin', 'SinkBasin')
    names.setdefault('bathtubbasin', 'BathtubBasin')
    return names


def pddl_params(traj: dict[str, Any]) -> PddlParams:
    p = traj['pddl_params']
    return PddlParams(object_target=p.get('object_target', '') or '',
                      parent_target=p.get('parent_target', '') or '',
                      mrecep_target=p.get('mrecep_target', '') or '',
                      toggle_target=p.get('toggle_target', '') or '',
                      object_sliced=bool(p.get('object_sliced', False)))


def _camel(name: str, directory: str | None) -> str:
    return type_names(directory).get(name.lower(), name)


def _parent_type(scene: Scene | None, object_id: str) -> str:
    if scene is None or object_id not in scene.objects:
        return ''
    parent = scene.objects[object_id].parent
    return scene.objects[parent].object_type if parent and parent in scene.objects else ''


def _subgoal(k: int, sub: dict[str, Any], held: str, scene: Scene | None,
             directory: str | None) -> SubgoalSpec:
    pa, da = sub['planner_action'], sub['discrete_action']
    kind = da['action']
    args = [_camel(a, directory) for a in da.get('args', [])]
    oid = pa.get('objectId', '')
    if kind in ('PickupObject', 'SliceObject'):
        coord = pa.get('coordinateReceptacleObjectId')
        container = coord[0] if coord and kind == 'PickupObject' else _parent_type(scene, oid)
        return SubgoalSpec(k, kind, object_type(oid) if oid else args[0], container, '',
                           (oid,) if oid else ())
    if kind == 'ToggleObject':
        return SubgoalSpec(k, kind, object_type(oid) if oid else args[0], '', '',
                           (oid,) if oid else ())
    if kind == 'PutObject':
        recep = pa.get('receptacleObjectId', '')
        return SubgoalSpec(k, kind, object_type(oid), '', object_type(recep), (oid, recep))
    if kind in _INTO:
        target = object_type(held) if held else (args[0] if args else '')
        into = object_type(oid) if oid else _INTO[kind]
        return SubgoalSpec(k, kind, target, '', into, tuple(i for i in (held, oid) if i))
    return SubgoalSpec(k, kind, args[0] if args else '')


def _goto(k: int, nxt: SubgoalSpec | None, lead: str, scene: Scene | None) -> SubgoalSpec:
    ids = (lead,) if lead else ()
    if nxt is None:
        return SubgoalSpec(k, GOTO, '', object_ids=ids)
    if nxt.type in ('PickupObject', 'SliceObject'):
        return SubgoalSpec(k, GOTO, nxt.target, nxt.container, '', ids)
    if nxt.type == 'PutObject':
        recep = nxt.object_ids[1] if len(nxt.object_ids) > 1 else ''
        movable = scene is not None and recep in scene.objects and \
            scene.objects[recep].kind.movable_receptacle
        return SubgoalSpec(k, GOTO, nxt.receptacle,
                           _parent_type(scene, recep) if movable else '', '', ids)
    if nxt.type in _INTO:
        return SubgoalSpec(k, GOTO, nxt.receptacle, '', '', ids)
    return SubgoalSpec(k, GOTO, nxt.target, '', '', ids)


def subgoals(traj: dict[str, Any], instructions: tuple[str, ...], scene: Scene | None = None,
             directory: str | None = None) -> tuple[SubgoalSpec, ...]:
    """The expert's subgoals (final NoOp dropped) with their instructions."""
    high = [h for h in traj['plan']['high_pddl'] if h['discrete_action']['action'] != 'NoOp']
    lows = traj['plan']['low_actions']
    held_before: dict[int, str] = {}
    leads: dict[int, str] = {}
    held = ''
    for low in lows:
        idx = low['high_idx']
        held_before.setdefault(idx, held)
        api = low['api_action']
        target = interaction_target(low)
        if target:
            leads.setdefault(idx, target)
        if api['action'] == 'PickupObject':
            held = api.get('objectId', '')
        elif api['action'] == 'PutObject':
            held = ''
    specs: dict[int, SubgoalSpec] = {}
    for k, sub in enumerate(high):
        if sub['discrete_action']['action'] != GOTO:
            specs[k] = _subgoal(k, sub, held_before.get(k, ''), scene, directory)
    for k, sub in enumerate(high):
        if sub['discrete_action']['action'] == GOTO:
            specs[k] = _goto(k, specs.get(k + 1), leads.get(k + 1, ''), scene)
    out = []
    for k in range(len(high)):
        text = instructions[k] if k < len(instructions) else ''
        s = specs[k]
        out.append(SubgoalSpec(s.index, s.type, s.target, s.container, s.receptacle,
                               s.object_ids, text))
    return tuple(out)


def expert_actions(traj: dict[str, Any]) -> tuple[ExpertAction, ...]:
    return tuple(ExpertAction(low['api_action']['action'], interaction_target(low),
                              int(low['high_idx'])) for low in traj['plan']['low_actions'])


def task_spec(traj: dict[str, Any], annotation: int, split: str, index: int, seed: int = 0,
              scene: Scene | None = None, directory: str | None = None) -> TaskSpec:
    """The task of annotation ``annotation`` of a trajectory."""
    anns = traj['turk_annotations']['anns']
    ann = anns[annotation]
    instructions = tuple(str(t).strip() for t in ann.get('high_descs', []))
    return TaskSpec(
        task_id=f"{traj['task_id']}/{annotation}", task_type=traj['task_type'],
        pddl=pddl_params(traj), goal_text=str(ann.get('task_desc', '')).strip(),
        instructions=instructions,
        subgoals=subgoals(traj, instructions, scene, directory),
        expert_actions=expert_actions(traj), scene_id=traj['scene']['floor_plan'],
        split=split, index=index, seed=seed)
