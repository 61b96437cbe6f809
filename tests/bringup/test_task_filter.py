"""``orchestrate.py eval --floor-plans``: the tasks of chosen floor plans (no graph)."""

from __future__ import annotations

import pytest

from amslam_bringup.evaluation import select_indices
from amslam_bringup.shards import WHOLE, Shard
from amslam_bringup.task_filter import floor_plan_tasks, tasks_on
from amslam_mapping.segmenter.data import VALIDATION_FLOOR_PLANS, floor_plan_filter
from amslam_sim.alfred.data import has_data
from amslam_sim.alfred.store import TrajectoryRef


def _ref(floor_plan: str, annotations: int) -> TrajectoryRef:
    return TrajectoryRef('f', 0, floor_plan, 't', 'pick_and_place_simple', annotations)


def test_every_annotation_of_a_kept_trajectory_is_a_task() -> None:
    refs = [_ref('FloorPlan1', 3), _ref('FloorPlan2', 2), _ref('FloorPlan1', 1)]
    assert tasks_on(refs, {'FloorPlan1'}) == [0, 1, 2, 5]
    assert tasks_on(refs, {'FloorPlan2'}) == [3, 4]
    assert tasks_on(refs, {'FloorPlan9'}) == []


def test_start_stride_and_episodes_count_within_the_filtered_tasks() -> None:
    candidates = [4, 9, 17, 30, 31, 50]
    assert select_indices(0, 3, 2, WHOLE, set(), candidates) == [4, 17, 31]
    assert select_indices(1, 10, 2, WHOLE, set(), candidates) == [9, 30, 50]   # stops at the end
    assert select_indices(0, 6, 1, Shard(1, 2), {30}, candidates) == [9, 50]   # shard, then done
    assert select_indices(0, 3, 2, WHOLE, set()) == [0, 2, 4]                  # no filter


def test_segmenter_validation_names_the_held_out_train_floor_plans() -> None:
    assert floor_plan_filter(' segmenter-validation ,FloorPlan1') == {
        'FloorPlan1', *VALIDATION_FLOOR_PLANS}
    assert floor_plan_filter('') == frozenset()


def test_a_filter_needs_an_alfred_split() -> None:
    with pytest.raises(ValueError, match='needs an ALFRED split'):
        floor_plan_tasks('valid_unseen', {'FloorPlan1'})


@pytest.mark.skipif(not has_data(), reason='ALFRED data directory not found')
def test_the_held_out_slice_of_alfred_train_is_on_those_floor_plans_only() -> None:
    from amslam_sim.alfred.replica import AlfredReplicaProvider

    replica = AlfredReplicaProvider()
    indices = floor_plan_tasks('alfred_train', VALIDATION_FLOOR_PLANS)
    assert len(indices) > 500
    chosen = select_indices(0, 20, len(indices) // 20, WHOLE, set(), indices)
    plans = {replica.locate('alfred_train', i).trajectory.floor_plan for i in chosen}
    assert plans <= VALIDATION_FLOOR_PLANS and len(plans) >= 4
    types = {replica.locate('alfred_train', i).trajectory.task_type for i in chosen}
    assert len(types) == 7                       # the stride spreads it over the task types
    with pytest.raises(ValueError, match=r'its floor plans: .*FloorPlan1,'):
        floor_plan_tasks('alfred_train', {'FloorPlan999'})
