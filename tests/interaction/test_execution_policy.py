"""Oracle interaction decompositions per subgoal type, mask sources, subgoal sources."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from amslam_interaction.interaction_policy import (
    InteractionContext,
    InteractionPlanError,
    MaskReply,
    OracleInteractionPolicy,
    OracleMaskSource,
    is_openable,
)
from amslam_interaction.subgoal_source import (
    OracleSubgoalSource,
    ParserSubgoalSource,
    Subgoal,
    SubgoalSourceError,
)

POLICY = OracleInteractionPolicy()
HOLDING_APPLE = InteractionContext(held_type='Apple', held_id='Apple|1')


def steps(sg: Subgoal, ctx: InteractionContext | None = None) -> list[str]:
    return [str(s) for s in POLICY.plan(sg, ctx or InteractionContext())]


def test_heat_cool_clean_are_alfreds_expert_sequences() -> None:
    assert steps(Subgoal(1, 'HeatObject', 'Apple')) == [
        'OpenObject Microwave', 'PutObject Microwave', 'CloseObject Microwave',
        'ToggleObjectOn Microwave', 'ToggleObjectOff Microwave', 'OpenObject Microwave',
        'PickupObject Apple', 'CloseObject Microwave']
    assert steps(Subgoal(1, 'CoolObject', ''), HOLDING_APPLE) == [
        'OpenObject Fridge', 'PutObject Fridge', 'CloseObject Fridge', 'OpenObject Fridge',
        'PickupObject Apple', 'CloseObject Fridge']
    assert steps(Subgoal(1, 'CleanObject', 'Mug')) == [
        'PutObject SinkBasin', 'ToggleObjectOn Faucet', 'ToggleObjectOff Faucet',
        'PickupObject Mug']
    plan = POLICY.plan(Subgoal(1, 'CleanObject', 'Mug'), InteractionContext())
    assert [s.reacquire for s in plan] == [False, False, False, True]


def test_slice_toggle_pickup_put() -> None:
    assert steps(Subgoal(2, 'SliceObject', 'Bread')) == ['SliceObject Bread']
    assert steps(Subgoal(2, 'ToggleObject', 'DeskLamp')) == ['ToggleObjectOn DeskLamp']
    assert steps(Subgoal(2, 'PickupObject', 'Apple', 'CounterTop')) == ['PickupObject Apple']
    # openable receptacles are opened first and closed after, as ALFRED's expert plans it
    assert steps(Subgoal(2, 'PickupObject', 'Egg', 'Fridge')) == [
        'OpenObject Fridge', 'PickupObject Egg', 'CloseObject Fridge']
    assert steps(Subgoal(3, 'PutObject', 'Apple', receptacle='Microwave')) == [
        'OpenObject Microwave', 'PutObject Microwave', 'CloseObject Microwave']
    assert steps(Subgoal(3, 'PutObject', 'Apple', receptacle='DiningTable')) == [
        'PutObject DiningTable']
    assert is_openable('Drawer') and is_openable('Cabinet') and not is_openable('CounterTop')
    assert not is_openable('NoSuchType')


def test_parser_subgoals_take_objects_from_the_context() -> None:
    after_fridge = InteractionContext(nav_target='Fridge')
    assert steps(Subgoal(3, 'PutObject', source='parser'), after_fridge) == [
        'OpenObject Fridge', 'PutObject Fridge', 'CloseObject Fridge']
    after_apple = InteractionContext(nav_target='Apple', nav_container='Cabinet')
    assert steps(Subgoal(1, 'PickupObject', source='parser'), after_apple) == [
        'OpenObject Cabinet', 'PickupObject Apple', 'CloseObject Cabinet']
    # the container belongs to the navigation target only
    other = InteractionContext(nav_target='Knife', nav_container='Drawer')
    assert steps(Subgoal(1, 'PickupObject', 'Apple'), other) == ['PickupObject Apple']
    assert steps(Subgoal(4, 'HeatObject', source='parser'), HOLDING_APPLE)[6] == (
        'PickupObject Apple')


def test_planned_instances_decide_what_is_opened() -> None:
    def plan(sg: Subgoal, lead: str) -> list[tuple[str, str, str]]:
        ctx = InteractionContext(nav_target=sg.target, nav_container=sg.container,
                                 nav_object_ids=(lead,))
        return [(s.action, s.object_type, s.object_id) for s in POLICY.plan(sg, ctx)]

    bowl = Subgoal(1, 'PickupObject', 'Bowl', 'Cabinet', object_ids=('Bowl|2',))
    # the expert went to open Cabinet|4 (its first action there): that cabinet, not any
    assert plan(bowl, 'Cabinet|4') == [('OpenObject', 'Cabinet', 'Cabinet|4'),
                                       ('PickupObject', 'Bowl', 'Bowl|2'),
                                       ('CloseObject', 'Cabinet', 'Cabinet|4')]
    # the expert went to the bowl itself: the cabinet is open already, nothing to open
    assert plan(bowl, 'Bowl|2') == [('PickupObject', 'Bowl', 'Bowl|2')]
    put = Subgoal(3, 'PutObject', 'Cup', receptacle='Drawer', object_ids=('Cup|1', 'Drawer|9'))
    assert plan(put, 'Drawer|9') == [('OpenObject', 'Drawer', 'Drawer|9'),
                                     ('PutObject', 'Drawer', 'Drawer|9'),
                                     ('CloseObject', 'Drawer', 'Drawer|9')]
    on_table = Subgoal(3, 'PutObject', 'Cup', receptacle='Mug', object_ids=('Cup|1', 'Mug|5'))
    assert plan(on_table, 'Cabinet|4') == [('OpenObject', 'Cabinet', 'Cabinet|4'),
                                           ('PutObject', 'Mug', 'Mug|5'),
                                           ('CloseObject', 'Cabinet', 'Cabinet|4')]
    heat = Subgoal(3, 'HeatObject', 'Bowl', receptacle='Microwave',
                   object_ids=('Bowl|2', 'Microwave|3'))
    steps_ = POLICY.plan(heat, InteractionContext(nav_object_ids=('Microwave|3',)))
    assert {s.object_id for s in steps_ if s.object_type == 'Microwave'} == {'Microwave|3'}
    assert [s.object_id for s in steps_ if s.action == 'PickupObject'] == ['Bowl|2']
    clean = Subgoal(3, 'CleanObject', 'Mug', receptacle='SinkBasin',
                    object_ids=('Mug|1', 'SinkBasin|2', 'Faucet|3'))
    assert [s.object_id for s in POLICY.plan(clean, InteractionContext())] == [
        'SinkBasin|2', 'Faucet|3', 'Faucet|3', 'Mug|1']


def test_plan_errors() -> None:
    with pytest.raises(InteractionPlanError, match='not an interaction'):
        POLICY.plan(Subgoal(0, 'GotoLocation', 'Apple'), InteractionContext())
    with pytest.raises(InteractionPlanError, match='not an interaction'):
        POLICY.plan(Subgoal(0, 'Dance', 'Apple'), InteractionContext())
    with pytest.raises(InteractionPlanError, match='nothing held'):
        POLICY.plan(Subgoal(0, 'CoolObject'), InteractionContext())
    with pytest.raises(InteractionPlanError, match='receptacle'):
        POLICY.plan(Subgoal(0, 'PutObject', 'Apple'), HOLDING_APPLE)


def test_oracle_mask_source() -> None:
    calls = []
    mask = np.zeros((4, 4), dtype=bool)
    mask[1:3, 1:3] = True

    def fetch(object_type: str, prefer: str, exclude: tuple[str, ...] = ()) -> MaskReply:
        calls.append((object_type, prefer, exclude))
        if object_type == 'Apple':
            return MaskReply(True, '', 'Apple|2', mask)
        return MaskReply(False, f"no '{object_type}' is visible")

    source = OracleMaskSource(fetch)
    det = source.mask('Apple', 'Apple|2')
    assert det is not None and det.area == 4 and det.confidence == 1.0
    assert det.object_id == 'Apple|2'
    assert source.mask('Fridge') is None and 'Fridge' in source.last_message
    assert [d.object_type for d in source.detect(['Fridge', 'Apple'])] == ['Apple']
    assert calls[0] == ('Apple', 'Apple|2', ())
    assert source.mask('Apple', '', ('Apple|2',)) is not None
    assert calls[-1] == ('Apple', '', ('Apple|2',))  # the exclusions reach the service


def _subgoal_msg(**kw):
    base = dict(index=0, type='GotoLocation', target='', container='', receptacle='',
                instruction='', source='oracle')
    base.update(kw)
    return SimpleNamespace(**base)


def test_oracle_subgoal_source() -> None:
    reply = SimpleNamespace(success=True, message='', subgoals=[
        _subgoal_msg(index=0, target='Apple', container='None'),
        _subgoal_msg(index=1, type='PickupObject', target='Apple')])
    got = OracleSubgoalSource(lambda: reply).subgoals([])
    assert got == [Subgoal(0, 'GotoLocation', 'Apple'), Subgoal(1, 'PickupObject', 'Apple')]
    refused = SimpleNamespace(success=False, message='no episode', subgoals=[])
    with pytest.raises(SubgoalSourceError, match='no episode'):
        OracleSubgoalSource(lambda: refused).subgoals([])
    bad = SimpleNamespace(success=True, message='', subgoals=[_subgoal_msg(type='Fly')])
    with pytest.raises(SubgoalSourceError, match='Fly'):
        OracleSubgoalSource(lambda: bad).subgoals([])


def test_parser_subgoal_source_pairs_each_instruction_with_the_next() -> None:
    seen = []

    def parse(text: str, following: str):
        seen.append((text, following))
        if text.startswith('Walk'):
            return SimpleNamespace(success=True, message='', is_navigation=True,
                                   subgoal_type='GotoLocation', target='Apple',
                                   container='None')
        return SimpleNamespace(success=True, message='', is_navigation=False,
                               subgoal_type='PickupObject', target='', container='')

    got = ParserSubgoalSource(parse).subgoals(['Walk to the apple.', 'Pick up the apple.'])
    assert seen == [('Walk to the apple.', 'Pick up the apple.'), ('Pick up the apple.', '')]
    assert got == [Subgoal(0, 'GotoLocation', 'Apple', '', '', 'Walk to the apple.', 'parser'),
                   Subgoal(1, 'PickupObject', '', '', '', 'Pick up the apple.', 'parser')]
    with pytest.raises(SubgoalSourceError, match='no step-by-step'):
        ParserSubgoalSource(parse).subgoals(['', '  '])
    refuse = SimpleNamespace(success=False, message='empty instruction')
    with pytest.raises(SubgoalSourceError, match='empty instruction'):
        ParserSubgoalSource(lambda a, b: refuse).subgoals(['x'])

    def unavailable(a: str, b: str):
        raise SubgoalSourceError('/amslam/parse_instruction is not available')

    with pytest.raises(SubgoalSourceError, match='not available'):
        ParserSubgoalSource(unavailable).subgoals(['Walk to the apple.'])


def test_parser_subgoal_source_keeps_the_probable_other_readings_as_alternatives() -> None:
    reply = SimpleNamespace(
        success=True, message='', is_navigation=True, subgoal_type='GotoLocation',
        target='Bowl', container='Dresser',
        candidate_targets=['Bowl', 'Bowl', 'Vase', 'Bowl', 'Bowl', 'Vase'],
        candidate_containers=['Dresser', 'Shelf', 'None', 'TVStand', 'Shelf', 'Box'],
        candidate_probabilities=[0.34, 0.31, 0.09, 0.08, 0.06, 0.01])
    got = ParserSubgoalSource(lambda a, b: reply).subgoals(['Go to the TV stand.'])
    # the first reading is the subgoal itself; duplicates and improbable ones are left out
    assert got[0].target == 'Bowl' and got[0].container == 'Dresser'
    assert got[0].alternatives == (('Bowl', 'Shelf'), ('Vase', ''), ('Bowl', 'TVStand'))
    strict = ParserSubgoalSource(lambda a, b: reply, min_alternative_probability=0.2)
    assert strict.subgoals(['Go to the TV stand.'])[0].alternatives == (('Bowl', 'Shelf'),)
    old = SimpleNamespace(**{k: v for k, v in vars(reply).items()
                             if not k.startswith('candidate_')})
    assert ParserSubgoalSource(lambda a, b: old).subgoals(['x'])[0].alternatives == ()
