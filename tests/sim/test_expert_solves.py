"""The expert solves sampled tasks of every type (and the sliced variants) in every split, with
ALFRED's subgoal decompositions, from the start state, without a failed action."""

from __future__ import annotations

import numpy as np
import pytest

from amslam_common.vocabulary import TASK_TYPES
from amslam_sim.actions.interaction import in_sweep
from amslam_sim.benchmark.registry import TaskSpec
from amslam_sim.expert.demonstrations import Demonstration, replay, run_plan, sim_config_for_expert
from amslam_sim.scenes import procedural
from amslam_sim.scenes.splits import ROOM_TYPES, SPLITS
from amslam_sim.simulator import Simulator
from amslam_sim.tasks.provider import ROOM_TASK_TYPES, apply_changes
from amslam_sim.tasks.sampling import TaskDraft, sample
from amslam_sim.world.scene import Scene

SPLIT_NAMES = tuple(SPLITS)
SLICED_TYPES = ('pick_and_place_simple', 'pick_two_obj_and_place',
                'pick_clean_then_place_in_recep', 'pick_heat_then_place_in_recep',
                'pick_cool_then_place_in_recep', 'pick_and_place_with_movable_recep')
DECOMPOSITION = {
    'HeatObject': ['OpenObject', 'PutObject', 'CloseObject', 'ToggleObjectOn',
                   'ToggleObjectOff', 'OpenObject', 'PickupObject', 'CloseObject'],
    'CoolObject': ['OpenObject', 'PutObject', 'CloseObject', 'OpenObject', 'PickupObject',
                   'CloseObject'],
    'CleanObject': ['PutObject', 'ToggleObjectOn', 'ToggleObjectOff', 'PickupObject'],
}


def _room_for(task_type: str, split: str) -> str:
    rooms = [r for r in ROOM_TYPES if task_type in ROOM_TASK_TYPES[r]]
    return rooms[SPLIT_NAMES.index(split) % len(rooms)]


def _scene(split: str, room: str, seed: int) -> Scene:
    per_type = SPLITS[split] // len(ROOM_TYPES)
    number = (seed * 7) % per_type
    return procedural.scene_for(split, ROOM_TYPES.index(room) * per_type + number, seed)


def solve(split: str, task_type: str, sliced: bool) -> tuple[Scene, TaskDraft, Demonstration]:
    """Sample a task (trying a few arrangements) and run the expert on it."""
    room = 'kitchen' if sliced else _room_for(task_type, split)
    for seed in range(6):
        scene = _scene(split, room, seed)
        draft = sample(scene, task_type, np.random.default_rng(seed), sliced=sliced)
        if draft is None:
            continue
        start = apply_changes(scene, draft)
        task = TaskSpec('test', task_type, draft.pddl, '', (), (), (), '', split, 0, seed)
        sim = Simulator(sim_config_for_expert())
        sim.reset_scene(start)
        return start, draft, run_plan(sim, draft.plan, task)
    pytest.fail(f'no {task_type} (sliced={sliced}) task sampled in {split} {room}')


def check(start: Scene, draft: TaskDraft, demo: Demonstration) -> None:
    assert demo.success, demo.message
    assert demo.goal is not None and demo.goal.success
    # Replaying the demonstration in a fresh, standard simulator fails no action.
    task = TaskSpec('test', draft.task_type, draft.pddl, '', (), (), tuple(demo.actions), '',
                    'x', 0, 0)
    sim = Simulator()
    sim.reset_scene(start)
    n, message = replay(sim, task)
    assert n == len(demo.actions), message
    assert sim.state.failure_count == 0
    # Subgoal indices run in order over all subgoals; navigation only in GotoLocation or
    # inside interaction subgoals' own adjustments; no empty GotoLocation.
    idx = [a.subgoal_index for a in demo.actions]
    assert idx == sorted(idx) and set(idx) == set(range(len(demo.subgoals)))
    for sg in demo.subgoals:
        acts = [a.action for a in demo.actions if a.subgoal_index == sg.index]
        if sg.type == 'GotoLocation':
            assert acts and all(a in ('MoveAhead', 'RotateLeft', 'RotateRight', 'LookUp',
                                      'LookDown') for a in acts)
            assert sg.target
        else:
            inter = [a for a in acts if a not in ('MoveAhead', 'RotateLeft', 'RotateRight',
                                                   'LookUp', 'LookDown')]
            if sg.type in DECOMPOSITION:
                assert inter == DECOMPOSITION[sg.type], (sg.type, inter)
            assert sg.target, sg


@pytest.mark.parametrize('split', SPLIT_NAMES)
@pytest.mark.parametrize('task_type', TASK_TYPES)
def test_expert_solves_every_task_type(split: str, task_type: str) -> None:
    check(*solve(split, task_type, sliced=False))


@pytest.mark.parametrize('split', ('train', 'valid_unseen'))
@pytest.mark.parametrize('task_type', SLICED_TYPES)
def test_expert_solves_sliced_variants(split: str, task_type: str) -> None:
    start, draft, demo = solve(split, task_type, sliced=True)
    assert draft.pddl.object_sliced
    check(start, draft, demo)
    types = [sg.type for sg in demo.subgoals]
    assert types[:2] == ['GotoLocation', 'PickupObject'] and 'SliceObject' in types[2:4]
    assert demo.subgoals[1].target in ('Knife', 'ButterKnife')  # a GotoLocation with nothing
    # to do (the target beside the knife) is dropped, as ALFRED's planner does
    assert any(sg.type == 'PickupObject' and sg.target.endswith('Sliced')
               for sg in demo.subgoals)


def test_doors_are_opened_and_closed_from_outside_their_sweep() -> None:
    start, draft, demo = solve('train', 'pick_cool_then_place_in_recep', sliced=False)
    check(start, draft, demo)
    fridge = next(o for o in start.objects.values() if o.object_type == 'Fridge')
    opened = [(a, p) for a, p in zip(demo.actions, demo.poses, strict=True)
              if a.action in ('OpenObject', 'CloseObject') and a.object_id == fridge.object_id]
    assert len(opened) >= 4
    for _a, pose in opened:
        assert not in_sweep(fridge, (pose.i * 0.25, pose.j * 0.25))
