"""Label extraction: hand-picked ALFRED trajectories of every task type, and synthetic plans."""

from __future__ import annotations

import gzip
import json
from functools import lru_cache
from pathlib import Path

import pytest

from amslam_interaction.parsers import alfred_data as data
from amslam_interaction.parsers import labels
from amslam_interaction.parsers.tokenizer import OBJECT_NAMES, camel_words
from amslam_sim.alfred import data as alfred_data

needs_data = pytest.mark.skipif(not alfred_data.has_data(), reason='ALFRED data directory missing')

N = labels.NO_CONTAINER
# alfred_valid_seen task_id -> (task type, [(GotoLocation index, target, container)]), read off
# the plans by hand (shipped rules: labels.DEFAULT_RULES).
HAND_PICKED: dict[str, tuple[str, list[tuple[int, str, str]]]] = {
    'trial_T20190909_044715_250790': ('look_at_obj_in_light', [
        (0, 'AlarmClock', 'Dresser'), (2, 'DeskLamp', N)]),
    'trial_T20190908_050633_745514': ('pick_and_place_simple', [
        (0, 'Book', 'Bed'), (2, 'SideTable', N)]),
    'trial_T20190908_233553_192059': ('pick_and_place_with_movable_recep', [
        (0, 'ButterKnife', 'DiningTable'), (2, 'Cup', N), (5, 'DiningTable', N)]),
    'trial_T20190909_002950_338362': ('pick_and_place_with_movable_recep', [
        (0, 'Pan', 'StoveBurner'), (2, 'CounterTop', N),
        (6, 'Knife', 'SinkBasin'),  # the plan names no receptacle: spatial rule ("on the sink")
        (8, 'Apple', 'Pan')]),  # sliced where it was put: in the pan
    'trial_T20190907_151802_277016': ('pick_clean_then_place_in_recep', [
        (0, 'Knife', 'DiningTable'), (2, 'Apple', 'DiningTable'), (4, 'DiningTable', N),
        (6, 'Apple', 'DiningTable'), (8, 'SinkBasin', N), (10, 'DiningTable', N)]),
    'trial_T20190909_044933_815840': ('pick_cool_then_place_in_recep', [
        (0, 'Apple', 'Microwave'), (2, 'Fridge', N), (4, 'CounterTop', N)]),
    'trial_T20190907_060234_011675': ('pick_heat_then_place_in_recep', [
        (0, 'Apple', 'DiningTable'), (2, 'Microwave', N), (4, 'DiningTable', N)]),
    'trial_T20190906_181501_970690': ('pick_two_obj_and_place', [
        (0, 'Lettuce', 'CounterTop'), (2, 'Fridge', N), (4, 'ButterKnife', 'SinkBasin'),
        (6, 'Lettuce', 'Fridge'), (10, 'Lettuce', 'CounterTop'), (12, 'Fridge', N)]),
}


@lru_cache(maxsize=1)
def _picked() -> dict[str, dict]:
    return {t['task_id']: t for t in data.load(split='alfred_valid_seen')
            if t['task_id'] in HAND_PICKED}


@needs_data
def test_hand_picked_cover_every_task_type() -> None:
    assert set(_picked()) == set(HAND_PICKED)
    assert {kind for kind, _ in HAND_PICKED.values()} == set(alfred_data.constants()['GOALS'])


@needs_data
@pytest.mark.parametrize('task_id', sorted(HAND_PICKED))
def test_navigation_targets_of_hand_picked(task_id: str) -> None:
    traj = _picked()[task_id]
    kind, expected = HAND_PICKED[task_id]
    assert traj['task_type'] == kind
    rows = labels.target_examples([traj])
    n_ann = len(list(labels.aligned_annotations(traj)))
    assert n_ann >= 1
    assert len(rows) == n_ann * len(expected)
    got = sorted({(r.index, r.target, r.container) for r in rows})
    assert got == sorted(expected)
    descs = dict(labels.aligned_annotations(traj))
    for r in rows:
        assert r.text == descs[r.annotation][r.index]
        assert r.next_text == descs[r.annotation][r.index + 1]


@needs_data
@pytest.mark.parametrize('task_id', sorted(HAND_PICKED))
def test_subgoal_labels_of_hand_picked(task_id: str) -> None:
    traj = _picked()[task_id]
    plan = labels.subgoals(traj)
    rows = labels.subgoal_examples([traj])
    for r in rows:
        assert r.subgoal_type == plan[r.index]['discrete_action']['action']
        assert r.subgoal_type in labels.SUBGOAL_TYPES
        assert r.is_navigation == (r.subgoal_type == 'GotoLocation')
    nav = {r.index for r in rows if r.is_navigation}
    assert nav == {i for i, _, _ in HAND_PICKED[task_id][1]}


@needs_data
def test_movable_receptacles_match_constants() -> None:
    assert set(alfred_data.constants()['MOVABLE_RECEPTACLES']) == labels.MOVABLE_RECEPTACLES


@needs_data
def test_tokenizer_compounds_are_alfreds_multi_word_names() -> None:
    multi = {o for o in alfred_data.constants()['OBJECTS'] if len(camel_words(o)) > 1}
    assert multi == set(OBJECT_NAMES)


@needs_data
def test_label_names_are_in_alfred_vocabulary() -> None:
    objects = set(alfred_data.constants()['OBJECTS'])
    for r in labels.target_examples(data.load(split='alfred_valid_seen')):
        assert r.target in objects
        assert r.container in objects or r.container == N


# --- synthetic plans: the rules without the data -------------------------------------------


def _goto(arg: str) -> dict:
    return {'discrete_action': {'action': 'GotoLocation', 'args': [arg]},
            'planner_action': {'action': 'GotoLocation', 'location': 'loc|0|0|0|30'}}


def _act(action: str, obj: str | None = None, rec: str | None = None,
         rec_id: str | None = None) -> dict:
    pa: dict = {'action': action}
    if obj is not None:
        pa['objectId'] = obj
        pa['coordinateObjectId'] = [obj.split('|')[0], [0, 0, 0, 0, 0, 0]]
    if rec is not None:
        pa['coordinateReceptacleObjectId'] = [rec, [0, 0, 0, 0, 0, 0]]
    if rec_id is not None:
        pa['receptacleObjectId'] = rec_id
    return {'discrete_action': {'action': action, 'args': []}, 'planner_action': pa}


def test_pickup_without_receptacle_has_no_container() -> None:
    plan = [_goto('baseballbat'), _act('PickupObject', 'BaseballBat|1|0|1')]
    assert labels.navigation_target(plan, 0) == ('BaseballBat', N)


def test_put_has_no_container() -> None:
    plan = [_goto('bowl'), _act('PutObject', 'Apple|1|1|1', 'Bowl', 'Bowl|2|1|2'),
            _act('PickupObject', 'Bowl|2|1|2', 'Shelf')]
    assert labels.navigation_target(plan, 0) == ('Bowl', N)
    fixed = [_goto('shelf'), _act('PutObject', 'Apple|1|1|1', 'Shelf', 'Shelf|2|1|2')]
    assert labels.navigation_target(fixed, 0) == ('Shelf', N)


def test_first_rules_put_into_movable_receptacle_uses_where_it_is_picked_later() -> None:
    plan = [_goto('bowl'), _act('PutObject', 'Apple|1|1|1', 'Bowl', 'Bowl|2|1|2'),
            _act('PickupObject', 'Bowl|2|1|2', 'Shelf')]
    assert labels.navigation_target(plan, 0, labels.FIRST_RULES) == ('Bowl', 'Shelf')
    fixed = [_goto('shelf'), _act('PutObject', 'Apple|1|1|1', 'Shelf', 'Shelf|2|1|2')]
    assert labels.navigation_target(fixed, 0, labels.FIRST_RULES) == ('Shelf', N)


def test_spatial_rule_only_for_objects_the_plan_has_not_moved() -> None:
    def where(object_id: str) -> str:
        return 'SideTable'

    picked = [_goto('apple'), _act('PickupObject', 'Apple|1|1|1')]
    assert labels.navigation_target(picked, 0, where=where) == ('Apple', 'SideTable')
    sliced = [_goto('apple'), _act('SliceObject', 'Apple|1|1|1')]
    assert labels.navigation_target(sliced, 0, where=where) == ('Apple', 'SideTable')
    # Put in the microwave before: the plan says where it is.
    moved = [_act('PutObject', 'Apple|1|1|1', 'Microwave', 'Microwave|0|1|0'), _goto('apple'),
             _act('PickupObject', 'Apple|1|1|1')]
    assert labels.navigation_target(moved, 1, where=where) == ('Apple', 'Microwave')
    # Picked up earlier and not put down anywhere the plan names: no guess from its start.
    held = [_act('PickupObject', 'Apple|1|1|1', 'CounterTop'), _goto('apple'),
            _act('SliceObject', 'Apple|1|1|1')]
    assert labels.navigation_target(held, 1, where=where) == ('Apple', N)


def test_slice_where_the_object_was_put_before() -> None:
    plan = [_act('PutObject', 'Apple|1|1|1', 'Microwave', 'Microwave|0|1|0'), _goto('apple'),
            _act('SliceObject', 'Apple|1|1|1'),
            _act('PickupObject', 'Apple|1|1|1|AppleSliced_0', 'CounterTop')]
    assert labels.navigation_target(plan, 1) == ('Apple', 'Microwave')


def test_slice_where_its_slices_are_picked_up() -> None:
    plan = [_goto('apple'), _act('SliceObject', 'Apple|1|1|1'), _goto('countertop'),
            _act('PutObject', 'Knife|3|1|3', 'CounterTop', 'CounterTop|0|1|0'), _goto('apple'),
            _act('PickupObject', 'Apple|1|1|1|AppleSliced_2', 'DiningTable')]
    assert labels.navigation_target(plan, 0) == ('Apple', 'DiningTable')
    assert labels.navigation_target(plan, 4) == ('Apple', 'DiningTable')
    # Another apple's slices say nothing about this one.
    other = [_goto('apple'), _act('SliceObject', 'Apple|1|1|1'),
             _act('PickupObject', 'Apple|1|1|10|AppleSliced_0', 'DiningTable')]
    assert labels.navigation_target(other, 0) == ('Apple', N)


def test_appliances_and_toggles() -> None:
    for action, rec in (('HeatObject', 'Microwave'), ('CoolObject', 'Fridge'),
                        ('CleanObject', 'SinkBasin')):
        plan = [_goto(rec.lower()), _act(action, f'{rec}|0|0|0', rec)]
        assert labels.navigation_target(plan, 0) == (rec, N)
    lamp = [_goto('desklamp'), _act('ToggleObject', 'DeskLamp|0|0|0', 'DeskLamp')]
    assert labels.navigation_target(lamp, 0) == ('DeskLamp', N)


def test_rule_errors() -> None:
    plan = [_goto('apple'), _act('PickupObject', 'Apple|1|1|1', 'CounterTop')]
    with pytest.raises(ValueError, match='not GotoLocation'):
        labels.navigation_target(plan, 1)
    with pytest.raises(ValueError, match='last one'):
        labels.navigation_target([_goto('apple')], 0)


def test_misaligned_annotations_are_skipped_and_noop_ignored() -> None:
    noop = {'discrete_action': {'action': 'NoOp', 'args': []}, 'planner_action': {'action': 'End'}}
    traj = {'task_id': 't', 'plan': {'high_pddl': [
        _goto('countertop'), _act('PickupObject', 'Apple|1|1|1', 'CounterTop'), noop]},
        'turk_annotations': {'anns': [
            {'high_descs': ['Go to the counter.', 'Pick up the apple.']},
            {'high_descs': ['Go to the counter.']},
            {'high_descs': ['Go to the counter.', 'Pick up the apple.', 'Extra.']}]}}
    subs = labels.subgoal_examples([traj])
    assert [(r.annotation, r.index, r.subgoal_type) for r in subs] == [
        (0, 0, 'GotoLocation'), (0, 1, 'PickupObject')]
    (tgt,) = labels.target_examples([traj])
    assert (tgt.text, tgt.next_text, tgt.target, tgt.container) == (
        'Go to the counter.', 'Pick up the apple.', 'Apple', 'CounterTop')


def test_first_trajectories_filters_like_alfred_data(tmp_path: Path) -> None:
    (tmp_path / 'constants.json').write_text('{}')
    (tmp_path / 'splits.json').write_text(json.dumps({'dev_unseen_floor_plans': ['FloorPlan7']}))
    plans = ['FloorPlan1', 'FloorPlan7', 'FloorPlan2', 'FloorPlan7', 'FloorPlan70', 'FloorPlan7']
    with gzip.open(tmp_path / 'train.jsonl.gz', 'wt') as f:
        for k, plan in enumerate(plans):
            sep = ' ' if k % 2 else ''  # both compact and spaced JSON
            f.write(json.dumps({'task_id': str(k), 'scene': {'floor_plan': plan}},
                               separators=(',', ':' + sep)) + '\n')
    directory = str(tmp_path)
    for split in ('alfred_dev_unseen', 'alfred_train'):
        full = list(alfred_data.iter_trajectories(split, directory))
        for count in (1, 2, 10):
            assert list(data.first_trajectories(split, count, directory)) == full[:count]
    dev = data.first_trajectories('alfred_dev_unseen', 10, directory)
    assert [t['task_id'] for t in dev] == ['1', '3', '5']
    assert [t['task_id'] for t in data.iter_file(tmp_path / 'train.jsonl.gz')] == [
        str(k) for k in range(6)]
