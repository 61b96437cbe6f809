"""ALFRED replica tasks: the provider's splits, index order, language, subgoals, expert, L*."""

from __future__ import annotations

import pytest

from amslam_sim.alfred import data as alfred_data
from amslam_sim.alfred.coords import object_type
from amslam_sim.benchmark import registry as benchmark
from tests.support.alfred import NEEDS_ALFRED

pytestmark = NEEDS_ALFRED


def test_splits_are_registered_with_the_benchmark(provider):
    names = benchmark.all_splits()
    for split in ('alfred_train', 'alfred_dev_unseen', 'alfred_valid_seen'):
        assert split in names
        assert benchmark.provider_for(split) is provider


def test_train_and_dev_unseen_split_the_train_file_by_floor_plan(provider):
    held = alfred_data.held_out_floor_plans()
    train = provider.trajectory_refs('alfred_train')
    dev = provider.trajectory_refs('alfred_dev_unseen')
    assert len(held) == 4 and held.isdisjoint({r.floor_plan for r in train})
    assert {r.floor_plan for r in dev} == held
    assert len({r.floor_plan for r in train}) == 104
    assert provider.size('alfred_train') == sum(r.n_annotations for r in train) > 20000
    assert provider.size('alfred_dev_unseen') == sum(r.n_annotations for r in dev) > 500
    assert provider.size('alfred_valid_seen') == sum(
        len(t['turk_annotations']['anns']) for t in alfred_data.load_split('alfred_valid_seen'))


def test_index_order_is_trajectories_then_annotations(provider):
    trajs = alfred_data.load_split('alfred_valid_seen')
    first, second = trajs[0], trajs[1]
    n0 = len(first['turk_annotations']['anns'])
    for index, (traj, ann) in enumerate([(first, a) for a in range(n0)] + [(second, 0)]):
        task = benchmark.episode('alfred_valid_seen', index).task
        want = traj['turk_annotations']['anns'][ann]
        assert task.task_id == f"{traj['task_id']}/{ann}"
        assert task.goal_text == want['task_desc'].strip()
        assert task.instructions == tuple(t.strip() for t in want['high_descs'])
        assert task.index == index and task.split == 'alfred_valid_seen'
    with pytest.raises(benchmark.TaskIndexError):
        benchmark.episode('alfred_valid_seen', provider.size('alfred_valid_seen'))


def test_task_has_pddl_subgoals_expert_and_path_length(provider):
    traj = alfred_data.load_split('alfred_valid_seen')[0]
    spec = benchmark.episode('alfred_valid_seen', 0)
    task = spec.task
    p = traj['pddl_params']
    assert task.task_type == traj['task_type']
    assert task.pddl.object_target == p['object_target']
    assert task.pddl.toggle_target == p['toggle_target']
    assert task.expert_steps == len(traj['plan']['low_actions'])  # L* for PLW
    high = [h for h in traj['plan']['high_pddl'] if h['discrete_action']['action'] != 'NoOp']
    assert [s.type for s in task.subgoals] == [h['discrete_action']['action'] for h in high]
    assert all(s.instruction for s in task.subgoals)
    for low, act in zip(traj['plan']['low_actions'], task.expert_actions, strict=True):
        assert act.action == low['api_action']['action']
        assert act.subgoal_index == low['high_idx']
        if act.action == 'PutObject':
            assert act.object_id == low['api_action']['receptacleObjectId']
        elif 'objectId' in low['api_action']:
            assert act.object_id == low['api_action']['objectId']
    pickup = next(s for s in task.subgoals if s.type == 'PickupObject')
    assert pickup.target == p['object_target'] and pickup.container
    goto = task.subgoals[pickup.index - 1]
    assert goto.type == 'GotoLocation' and goto.target == pickup.target
    assert spec.extras['floor_plan'] == traj['scene']['floor_plan'] == task.scene_id
    for s in task.subgoals:
        for oid in s.object_ids:
            assert oid in spec.scene.objects or object_type(oid).endswith('Sliced'), oid


def test_put_subgoals_name_the_receptacle(provider):
    for traj in alfred_data.load_split('alfred_valid_seen')[:30]:
        spec = provider.trajectory_episode(traj, 'alfred_valid_seen', 0)
        for sub in spec.task.subgoals:
            if sub.type == 'PutObject':
                assert sub.receptacle == object_type(sub.object_ids[1])
            if sub.type == 'HeatObject':
                assert sub.receptacle == 'Microwave'
            if sub.type == 'CoolObject':
                assert sub.receptacle == 'Fridge'
            if sub.type == 'CleanObject':
                assert sub.receptacle == 'SinkBasin'
