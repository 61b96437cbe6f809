"""Goal conditions on the end state of expert replays, hand-checked for one task of each type.

Each case replays one valid_seen trajectory in its replica and checks, besides
``goal_conditions``, the world state the task asks for, written out by hand from ALFRED's rules
(the object of the right type in a receptacle of the right type, heated / cooled / cleaned, held
under a lamp that is on...). At the start state the goal is not met.
"""

from __future__ import annotations

import pytest

from amslam_sim.alfred import data as alfred_data
from amslam_sim.benchmark.goals import goal_conditions

pytestmark = [
    pytest.mark.data,
    pytest.mark.skipif(not alfred_data.has_data(),
                       reason='no ALFRED data directory (set AMSLAM_ALFRED_DATA)'),
]

CASES = {
    'look_at_obj_in_light': 'trial_T20190909_044715_250790',
    'pick_and_place_simple': 'trial_T20190908_050633_745514',
    'pick_and_place_with_movable_recep': 'trial_T20190909_002950_338362',  # sliced apple
    'pick_clean_then_place_in_recep': 'trial_T20190907_151802_277016',
    'pick_cool_then_place_in_recep': 'trial_T20190909_044933_815840',
    'pick_heat_then_place_in_recep': 'trial_T20190907_060234_011675',
    'pick_two_obj_and_place': 'trial_T20190907_165826_194855',
}


@pytest.fixture(scope='module')
def replays():
    """task type -> (trajectory, simulator after the replay, met, total, met at start)."""
    from amslam_sim.alfred import replica as alfred_replica
    from amslam_sim.alfred.replay import replay
    from amslam_sim.simulator import Simulator

    provider = alfred_replica.provider()
    by_id = {t['task_id']: t for t in alfred_data.load_split('alfred_valid_seen')}
    out = {}
    for task_type, task_id in CASES.items():
        traj = by_id[task_id]
        assert traj['task_type'] == task_type
        spec = provider.trajectory_episode(traj, 'alfred_valid_seen', 0)
        start = goal_conditions(task_type, spec.task.pddl, spec.scene, None, set())
        sim = Simulator()
        result = replay(sim, traj, 'alfred_valid_seen', 0)
        out[task_type] = (traj, sim, result, start)
    return out


def _type_of(sim, object_id):
    return sim.scene.get(object_id).object_type


def _of_type(sim, name):
    return [o for o in sim.scene.objects.values() if o.object_type == name]


def _parent_type(sim, obj):
    return sim.scene.get(obj.parent).object_type if obj.parent else None


@pytest.mark.parametrize('task_type', list(CASES))
def test_replay_meets_every_condition_and_start_does_not(replays, task_type):
    _traj, _sim, result, start = replays[task_type]
    assert result.success and result.met == result.total, result
    assert start.met < start.total


def test_pick_and_place_simple(replays):
    traj, sim, result, _ = replays['pick_and_place_simple']
    p = traj['pddl_params']
    assert result.total == 1
    placed = [o for o in _of_type(sim, p['object_target'])
              if _parent_type(sim, o) == p['parent_target']]
    assert placed and sim.state.held_object is None


def test_pick_two_obj_and_place(replays):
    traj, sim, result, _ = replays['pick_two_obj_and_place']
    p = traj['pddl_params']
    assert result.total == 2
    parents = [o.parent for o in _of_type(sim, p['object_target'])
               if _parent_type(sim, o) == p['parent_target']]
    assert any(parents.count(r) >= 2 for r in parents)  # two in the same receptacle


def test_look_at_obj_in_light(replays):
    traj, sim, result, _ = replays['look_at_obj_in_light']
    p = traj['pddl_params']
    assert result.total == 2
    assert _type_of(sim, sim.state.held_object) == p['object_target']
    lamps = [o for o in _of_type(sim, p['toggle_target']) if o.is_toggled]
    assert lamps and any(lamp.object_id in sim.visible_objects() for lamp in lamps)


@pytest.mark.parametrize('task_type,state,into', [
    ('pick_clean_then_place_in_recep', 'is_clean', 'SinkBasin'),
    ('pick_heat_then_place_in_recep', 'is_heated', 'Microwave'),
    ('pick_cool_then_place_in_recep', 'is_cooled', 'Fridge'),
])
def test_state_then_place(replays, task_type, state, into):
    traj, sim, result, _ = replays[task_type]
    p = traj['pddl_params']
    assert result.total == 3 + int(p['object_sliced'])
    target = p['object_target'] + ('Sliced' if p['object_sliced'] else '')
    done = [o for o in _of_type(sim, target) if getattr(o, state)
            and _parent_type(sim, o) == p['parent_target']]
    assert done
    # the expert's route went through the appliance that changes the state
    visited = {_type_of(sim, a['api_action']['receptacleObjectId'])
               for a in traj['plan']['low_actions'] if a['api_action']['action'] == 'PutObject'}
    assert into in visited


def test_pick_and_place_with_movable_recep_sliced(replays):
    traj, sim, result, _ = replays['pick_and_place_with_movable_recep']
    p = traj['pddl_params']
    assert p['object_sliced'] and result.total == 4
    cut = next(a['api_action']['objectId'] for a in traj['plan']['low_actions']
               if a['api_action']['action'] == 'SliceObject')
    assert cut not in sim.scene.objects  # the apple was cut into pieces, named as ALFRED does
    pieces = [o for o in _of_type(sim, 'AppleSliced') if o.object_id.startswith(cut + '|')]
    assert pieces and all(o.is_sliced for o in pieces)
    holders = {o.parent for o in pieces if _parent_type(sim, o) == p['mrecep_target']}
    assert any(_parent_type(sim, sim.scene.get(h)) == p['parent_target'] for h in holders)
