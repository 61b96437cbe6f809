"""The task reader's core on synthetic plans and evidence (no data, no checkpoints, no ROS):
templates from plans, the constraints, and consistency of the joint search."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pytest

from amslam_interaction.parsers.labels import SUBGOAL_TYPES
from amslam_interaction.task_reader.constraints import Constraints
from amslam_interaction.task_reader.evidence import InstructionEvidence, Names
from amslam_interaction.task_reader.goal_model import HEADS, head_classes
from amslam_interaction.task_reader.reader import (
    SceneAlternatives,
    TaskReader,
    reading_subgoals,
)
from amslam_interaction.task_reader.search import Reading, TaskSearch, Weights
from amslam_interaction.task_reader.templates import (
    Template,
    TemplateBank,
    TemplateError,
    navigation_pairs,
    resolve,
    split_instance,
    template_of,
)

OBJECTS = ('Apple', 'AppleSliced', 'ButterKnife', 'CounterTop', 'DiningTable', 'DeskLamp',
           'Drawer', 'FloorLamp', 'Fridge', 'Knife', 'Microwave', 'Pencil', 'Pen', 'Plate',
           'SinkBasin', 'Desk', 'Dresser', 'Shelf', 'Bowl', 'Laptop')
NAMES = Names(('None', *OBJECTS), OBJECTS)
CONSTRAINTS = Constraints.from_constants({
    'VAL_RECEPTACLE_OBJECTS': {
        'CounterTop': ['Apple', 'AppleSliced', 'ButterKnife', 'Knife', 'Plate', 'Bowl'],
        'TableTop': ['Apple', 'AppleSliced', 'ButterKnife', 'Knife', 'Plate', 'Pencil', 'Pen',
                     'Bowl'],
        'Fridge': ['Apple', 'AppleSliced', 'Plate', 'Bowl'],
        'Microwave': ['Apple', 'AppleSliced', 'Plate'],
        'Drawer': ['ButterKnife', 'Knife', 'Pencil', 'Pen'],
        'Desk': ['Pencil', 'Pen', 'Laptop', 'Bowl'], 'Dresser': ['Pencil', 'Pen', 'Laptop', 'Bowl'],
        'Shelf': ['Pencil', 'Pen', 'Bowl'], 'Plate': ['Apple', 'AppleSliced'],
        'Bowl': ['Apple', 'AppleSliced', 'Pencil', 'Pen'], 'SinkBasin': ['Apple', 'Plate'],
    },
    'VAL_ACTION_OBJECTS': {'Heatable': ['Apple', 'AppleSliced', 'Plate'],
                           'Coolable': ['Apple', 'AppleSliced', 'Plate'],
                           'Cleanable': ['Apple', 'Plate', 'Knife', 'ButterKnife'],
                           'Sliceable': ['Apple'], 'Toggleable': ['DeskLamp', 'FloorLamp']},
    'MOVABLE_RECEPTACLES': ['Bowl', 'Plate'],
})


# ------------------------------------------------------------------ synthetic plans


def _oid(kind: str, n: int = 0, part: str = '') -> str:
    return f'{kind}|+0{n}.00|+00.90|-01.00' + (f'|{part}' if part else '')


def _goto(args: str) -> dict:
    return {'discrete_action': {'action': 'GotoLocation', 'args': [args]},
            'planner_action': {'action': 'GotoLocation', 'location': 'loc|1|2|0|30'}}


def _pickup(oid: str, recep: str | None) -> dict:
    pa = {'action': 'PickupObject', 'objectId': oid, 'coordinateObjectId': [oid.split('|')[0], []]}
    if recep:
        pa['coordinateReceptacleObjectId'] = [recep, []]
    return {'discrete_action': {'action': 'PickupObject', 'args': []}, 'planner_action': pa}


def _put(oid: str, recep_id: str) -> dict:
    return {'discrete_action': {'action': 'PutObject', 'args': []},
            'planner_action': {'action': 'PutObject', 'objectId': oid,
                               'receptacleObjectId': recep_id,
                               'coordinateReceptacleObjectId': [recep_id.split('|')[0], []]}}


def _appliance(action: str, kind: str, held: str) -> dict:
    return {'discrete_action': {'action': action, 'args': []},
            'planner_action': {'action': action, 'objectId': _oid(kind),
                               'coordinateObjectId': [held.split('|')[0], []],
                               'coordinateReceptacleObjectId': [kind, []]}}


def _slice(oid: str) -> dict:
    return {'discrete_action': {'action': 'SliceObject', 'args': []},
            'planner_action': {'action': 'SliceObject', 'objectId': oid,
                               'coordinateObjectId': [oid.split('|')[0], []]}}


def _traj(task_type: str, plan: list[dict], **pddl: object) -> dict:
    params = {'object_target': '', 'parent_target': '', 'mrecep_target': '', 'toggle_target': '',
              'object_sliced': False, **pddl}
    noop = {'discrete_action': {'action': 'NoOp', 'args': []}, 'planner_action': {}}
    return {'task_type': task_type, 'pddl_params': params,
            'plan': {'high_pddl': [*plan, noop]}}


APPLE, KNIFE = _oid('Apple'), _oid('Knife', 2)
HEAT = _traj('pick_heat_then_place_in_recep', [
    _goto('countertop'), _pickup(APPLE, 'CounterTop'), _goto('microwave'),
    _appliance('HeatObject', 'Microwave', APPLE), _goto('diningtable'),
    _put(APPLE, _oid('DiningTable', 3))],
    object_target='Apple', parent_target='DiningTable')
SLICED = _traj('pick_and_place_simple', [
    _goto('countertop'), _pickup(KNIFE, 'CounterTop'), _goto('fridge'), _slice(APPLE),
    _goto('diningtable'), _put(KNIFE, _oid('DiningTable', 3)), _goto('fridge'),
    _pickup(APPLE + '|AppleSliced_1', 'Fridge'), _goto('countertop'),
    _put(APPLE + '|AppleSliced_1', _oid('CounterTop', 4))],
    object_target='Apple', parent_target='CounterTop', object_sliced=True)
TWO = _traj('pick_two_obj_and_place', [
    _goto('desk'), _pickup(_oid('Pencil', 1), 'Desk'), _goto('drawer'),
    _put(_oid('Pencil', 1), _oid('Drawer', 5)), _goto('desk'), _pickup(_oid('Pencil', 2), 'Desk'),
    _goto('drawer'), _put(_oid('Pencil', 2), _oid('Drawer', 5))],
    object_target='Pencil', parent_target='Drawer')


def test_split_instance() -> None:
    assert split_instance(APPLE + '|AppleSliced_1') == (APPLE, True)
    assert split_instance('Sink|+00.10|+00.90|-01.00|SinkBasin') == (
        'Sink|+00.10|+00.90|-01.00|SinkBasin', False)


def test_template_of_a_heat_task_carries_one_object_through() -> None:
    template, assignment = template_of(HEAT)
    assert template.roles == ('object', 'appliance', 'parent')
    assert template.constants[1] == 'Microwave'
    assert dict(assignment.roles) == {'object': 'Apple', 'parent': 'DiningTable'}
    assert navigation_pairs(template, assignment) == {
        0: ('Apple', 'CounterTop'), 2: ('Microwave', 'None'), 4: ('DiningTable', 'None')}
    steps = resolve(template, assignment)
    # the same variable is picked, heated and put
    assert {steps[k].target for k in (1, 3, 5)} == {'Apple'}
    assert (steps[3].receptacle, steps[5].receptacle) == ('Microwave', 'DiningTable')


def test_template_of_a_sliced_task_returns_where_the_object_was() -> None:
    labels = {0: ('Knife', 'CounterTop'), 2: ('Apple', 'Fridge'), 4: ('DiningTable', 'None'),
              6: ('Apple', 'Fridge'), 8: ('CounterTop', 'None')}
    template, assignment = template_of(SLICED, labels)
    assert template.roles == ('knife', 'object', 'other', 'parent')
    # slicing and the later pickup of a slice refer to the same start location of the apple
    assert template.steps[2].container == template.steps[6].container
    assert template.steps[7].target.sliced
    steps = resolve(template, assignment)
    assert steps[7].target == 'AppleSliced' and steps[6].target == 'AppleSliced'
    assert navigation_pairs(template, assignment)[6] == ('Apple', 'Fridge')  # labels' naming
    with pytest.raises(TemplateError):
        template_of(SLICED, {**labels, 6: ('Apple', 'CounterTop')})  # inconsistent labels


def test_template_bank_counts_and_serialises() -> None:
    t1, _ = template_of(HEAT)
    t2, _ = template_of(TWO)
    bank = TemplateBank.build([t1, t1, t2])
    assert bank.of_length(6) == [t1] and bank.of_length(8) == [t2]
    assert bank.log_prior(t1) == pytest.approx(0.0)  # the only heat template
    again = TemplateBank.from_list(bank.to_list())
    assert again.counts == bank.counts
    assert Template.from_dict(t2.to_dict()) == t2


def test_constraints() -> None:
    assert CONSTRAINTS.accepts('DiningTable', 'Pencil') is True  # under ALFRED's TableTop
    assert CONSTRAINTS.accepts('Fridge', 'Pencil') is False
    assert CONSTRAINTS.accepts('Bathtub', 'Pencil') is None  # the table does not say
    assert CONSTRAINTS.role_allows('object', 'Apple', [('HeatObject', False)])
    assert not CONSTRAINTS.role_allows('object', 'Pencil', [('HeatObject', False)])
    assert CONSTRAINTS.role_allows('object', 'Apple', [('HeatObject', True)])  # AppleSliced
    assert not CONSTRAINTS.role_allows('knife', 'Apple', [])
    assert not CONSTRAINTS.role_allows('mrecep', 'Drawer', [])
    assert CONSTRAINTS.role_allows('lamp', 'DeskLamp', [('ToggleObject', False)])
    round_trip = Constraints.from_constants(CONSTRAINTS.to_constants())
    assert round_trip == CONSTRAINTS


# ------------------------------------------------------------------ synthetic evidence


def evidence(kind: str, pairs: Mapping[tuple[str, str], float]) -> InstructionEvidence:
    """Evidence of one instruction: subgoal type ``kind`` (p 0.99) and the (target, container)
    probabilities given (the rest share 1e-4 each)."""
    step = np.full(len(SUBGOAL_TYPES), np.log(0.01 / 7))
    step[SUBGOAL_TYPES.index(kind)] = np.log(0.99)
    joint = np.full((len(NAMES.containers), len(NAMES.targets)), 1e-4)
    for (t, c), p in pairs.items():
        joint[NAMES.container_index(c), NAMES.target_index(t)] = p
    joint /= joint.sum()
    cont = joint.sum(1)
    return InstructionEvidence(NAMES, step, np.log(cont), np.arange(len(NAMES.containers)),
                               np.log(joint / cont[:, None]))


def uniform_goal(**peaks: str) -> dict[str, dict[str, float]]:
    """Goal-model log-probabilities: uniform, or 0.9 on the class ``peaks`` give per head."""
    classes = head_classes(OBJECTS)
    out = {}
    for head in HEADS:
        n = len(classes[head])
        if head in peaks:
            rest = np.log(0.1 / (n - 1))
            out[head] = {c: (np.log(0.9) if c == peaks[head] else rest) for c in classes[head]}
        else:
            out[head] = {c: -np.log(n) for c in classes[head]}
    return out


def search(evs: Sequence[InstructionEvidence], templates: Sequence[Template],
           goal_logp: dict | None = None, **weights: float) -> list[Reading]:
    bank = TemplateBank.build(templates)
    return TaskSearch(evs, goal_logp or uniform_goal(), bank, CONSTRAINTS,
                      Weights(**weights)).readings()


def two_task_evidence(second: Mapping[tuple[str, str], float]) -> list[InstructionEvidence]:
    return [evidence('GotoLocation', {('Pencil', 'Desk'): 0.9}),
            evidence('PickupObject', {}),
            evidence('GotoLocation', {('Drawer', 'None'): 0.9}),
            evidence('PutObject', {}),
            evidence('GotoLocation', second),
            evidence('PickupObject', {}),
            evidence('GotoLocation', {('Drawer', 'None'): 0.9}),
            evidence('PutObject', {})]


def test_two_objects_of_one_type_even_where_one_instruction_says_otherwise() -> None:
    template, _ = template_of(TWO)
    evs = two_task_evidence({('Pen', 'Desk'): 0.55, ('Pencil', 'Desk'): 0.45})
    best = search(evs, [template])[0]
    pairs = navigation_pairs(best.template, best.assignment)
    assert pairs[4] == ('Pencil', 'Desk')  # the instruction alone says Pen
    assert pairs[0] == pairs[4] and pairs[2] == pairs[6] == ('Drawer', 'None')


def test_the_goal_text_decides_between_near_synonyms() -> None:
    template, _ = template_of(TWO)
    evs = two_task_evidence({('Pencil', 'Desk'): 0.9})
    evs[0] = evidence('GotoLocation', {('Pen', 'Desk'): 0.5, ('Pencil', 'Desk'): 0.4})
    plain = search(evs, [template])[0]
    assert navigation_pairs(plain.template, plain.assignment)[0] == ('Pencil', 'Desk')
    says_pen = search(evs, [template], uniform_goal(object='Pen'), goal=3.0)
    assert navigation_pairs(says_pen[0].template, says_pen[0].assignment)[0] == ('Pen', 'Desk')


def test_heat_goes_to_the_microwave_and_the_object_must_be_heatable() -> None:
    template, _ = template_of(HEAT)
    evs = [evidence('GotoLocation', {('Pencil', 'CounterTop'): 0.6,
                                     ('Apple', 'CounterTop'): 0.3}),
           evidence('PickupObject', {}),
           evidence('GotoLocation', {('Fridge', 'None'): 0.7, ('Microwave', 'None'): 0.2}),
           evidence('HeatObject', {}),
           evidence('GotoLocation', {('DiningTable', 'None'): 0.9}),
           evidence('PutObject', {})]
    best = search(evs, [template])[0]
    pairs = navigation_pairs(best.template, best.assignment)
    assert pairs[0] == ('Apple', 'CounterTop')  # a Pencil cannot be heated
    assert pairs[2] == ('Microwave', 'None')  # heat: the microwave, whatever step 2 says


def test_the_parent_must_accept_the_object() -> None:
    template, _ = template_of(HEAT)
    evs = [evidence('GotoLocation', {('Apple', 'CounterTop'): 0.9}),
           evidence('PickupObject', {}),
           evidence('GotoLocation', {('Microwave', 'None'): 0.9}),
           evidence('HeatObject', {}),
           evidence('GotoLocation', {('Drawer', 'None'): 0.6, ('DiningTable', 'None'): 0.3}),
           evidence('PutObject', {})]
    best = search(evs, [template])[0]
    assert navigation_pairs(best.template, best.assignment)[4] == ('DiningTable', 'None')
    for r in search(evs, [template]):  # no reading puts an apple in a drawer
        assert navigation_pairs(r.template, r.assignment)[4] != ('Drawer', 'None')


def test_subgoal_types_choose_the_template() -> None:
    heat, _ = template_of(HEAT)
    evs = [evidence('GotoLocation', {('Apple', 'CounterTop'): 0.9}),
           evidence('PickupObject', {}),
           evidence('GotoLocation', {('Microwave', 'None'): 0.9}),
           evidence('HeatObject', {}),
           evidence('GotoLocation', {('DiningTable', 'None'): 0.9}),
           evidence('PutObject', {})]
    cool = Template('pick_cool_then_place_in_recep', False, heat.roles, ('', 'Fridge', ''),
                    tuple(s if s.action != 'HeatObject' else type(s)('CoolObject', s.target,
                                                                     s.container, s.receptacle)
                          for s in heat.steps))
    readings = search(evs, [heat, cool])
    assert readings[0].template == heat
    assert readings[0].score > max(r.score for r in readings if r.template == cool)


def test_alternatives_come_from_the_next_readings() -> None:
    template, _ = template_of(TWO)
    evs = two_task_evidence({('Pencil', 'Desk'): 0.9})
    evs[0] = evidence('GotoLocation', {('Pencil', 'Desk'): 0.5, ('Pencil', 'Dresser'): 0.45})
    readings = search(evs, [template])
    subgoals = reading_subgoals(readings)
    assert (subgoals[0].target, subgoals[0].container) == ('Pencil', 'Desk')
    assert ('Pencil', 'Dresser') in subgoals[0].alternatives
    assert subgoals[3].type == 'PutObject' and subgoals[3].receptacle == 'Drawer'
    assert subgoals[1].target == 'Pencil' and subgoals[1].container == 'Desk'


def test_reader_falls_back_on_the_parsers_without_a_template() -> None:
    class FakeParser:
        def parse_batch(self, pairs):
            from amslam_interaction.parsers.inference import ParseResult

            return [ParseResult(True, 0.9, 'GotoLocation', 0.9, 'Apple', 0.9, 'None', 0.9)
                    for _ in pairs]

    template, _ = template_of(HEAT)
    reader = TaskReader(FakeParser(), None, TemplateBank.build([template]),  # type: ignore[arg-type]
                        CONSTRAINTS)
    got = reader._read(['Go to the apple.'], [evidence('GotoLocation', {})], uniform_goal())
    assert got.fallback and got.subgoals[0].target == 'Apple' and got.label_pairs == {
        0: ('Apple', 'None')}


def test_the_parsers_next_pairs_extend_the_alternatives() -> None:
    template, _ = template_of(TWO)
    evs = two_task_evidence({('Pencil', 'Desk'): 0.9})
    evs[2] = evidence('GotoLocation', {('Drawer', 'None'): 0.8, ('Shelf', 'None'): 0.15})
    readings = search(evs, [template])
    subgoals = reading_subgoals(readings, evs)
    assert subgoals[2].target == 'Drawer' and ('Shelf', '') in subgoals[2].alternatives
    assert all(c == '' for _, c in subgoals[2].alternatives)  # a put's receptacle: no container


def test_scene_alternatives_add_the_parsers_less_likely_targets() -> None:
    template, _ = template_of(TWO)
    evs = two_task_evidence({('Pencil', 'Desk'): 0.9})
    evs[2] = evidence('GotoLocation', {('Drawer', 'None'): 0.95, ('Shelf', 'None'): 0.01,
                                       ('Desk', 'None'): 0.004, ('CounterTop', 'None'): 0.0002})
    readings = search(evs, [template])
    plain = reading_subgoals(readings, evs)
    assert ('Desk', '') not in plain[2].alternatives  # under MIN_ALTERNATIVE_PROBABILITY
    scene = reading_subgoals(readings, evs, SceneAlternatives(floor=0.001, max_count=8))
    alts = scene[2].alternatives
    assert alts[:len(plain[2].alternatives)] == plain[2].alternatives  # the first tier first
    assert alts.index(('Shelf', '')) < alts.index(('Desk', '')) and ('CounterTop', '') not in alts
    few = reading_subgoals(readings, evs, SceneAlternatives(floor=1e-6, max_count=2))
    assert len(few[2].alternatives) == 2
    assert scene[1].alternatives == ()  # only navigations have readings
    with pytest.raises(ValueError):
        SceneAlternatives(floor=0.0)


def test_the_scene_floor_is_a_quantile_of_the_labels_the_parser_ranks_below_its_first() -> None:
    from amslam_interaction.task_reader.evaluation import GoldTask
    from amslam_interaction.task_reader.training import choose_scene_floor

    def task(label: str) -> GoldTask:
        return GoldTask('t', 0, 'FloorPlan2', 'pick_and_place_simple', 'g', ('go',), (),
                        {0: (label, 'None')}, True)

    probs = {'Shelf': 0.3, 'Desk': 0.05, 'CounterTop': 0.01}
    evs = [[evidence('GotoLocation', {('Drawer', 'None'): 0.6, **{(t, 'None'): p for t, p in
                                                                  probs.items()}})]]
    tasks = [task('Drawer'), task('Shelf'), task('Desk'), task('CounterTop')]
    got = choose_scene_floor(tasks, evs * 4, max_count=8, coverage=0.5)
    assert got['navigations'] == 4 and got['parser_top_target_wrong'] == 3
    assert got['label_among_next_targets'] == 3
    desk = math.exp(dict(evs[0][0].best_targets(4))['Desk'])
    assert got['floor'] == pytest.approx(desk)  # the middle of CounterTop's, Desk's, Shelf's
    assert got['labels_kept_at_floor'] == 2


def test_a_receptacle_no_navigation_names_is_where_the_agent_stands() -> None:
    # slice the apple in the fridge, put the knife down right there, pick up a slice, put it
    plan = [_goto('countertop'), _pickup(KNIFE, 'CounterTop'), _goto('fridge'), _slice(APPLE),
            _put(KNIFE, _oid('Fridge', 6)), _pickup(APPLE + '|AppleSliced_1', 'Fridge'),
            _goto('countertop'), _put(APPLE + '|AppleSliced_1', _oid('CounterTop', 4))]
    traj = _traj('pick_and_place_simple', plan, object_target='Apple',
                 parent_target='CounterTop', object_sliced=True)
    template, _ = template_of(traj)
    evs = [evidence('GotoLocation', {('Knife', 'CounterTop'): 0.9}),
           evidence('PickupObject', {}),
           evidence('GotoLocation', {('Apple', 'Fridge'): 0.9}),
           evidence('SliceObject', {}), evidence('PutObject', {}), evidence('PickupObject', {}),
           evidence('GotoLocation', {('CounterTop', 'None'): 0.9}), evidence('PutObject', {})]
    subgoals = reading_subgoals(search(evs, [template]), evs)
    assert subgoals[4].type == 'PutObject' and subgoals[4].receptacle == 'Fridge'
    assert subgoals[5].target == 'AppleSliced' and subgoals[5].container == 'Fridge'
