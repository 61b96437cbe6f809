"""Task sampling: ALFRED's parameter rules, room on receptacles, visibility, unmet goals."""

from __future__ import annotations

import numpy as np
import pytest
from simtest_helpers import cells, room

from amslam_common.vocabulary import TASK_TYPES
from amslam_sim.benchmark.goals import goal_conditions
from amslam_sim.scenes import procedural
from amslam_sim.tasks.provider import ROOM_TASK_TYPES
from amslam_sim.tasks.sampling import NOT_A_PARENT, Visibility, fits, piece_size, sample
from amslam_sim.world.catalogue import accepts
from amslam_sim.world.scene import Pose


@pytest.fixture(scope='module')
def kitchen():
    return procedural.scene_for('train', 3, 11)


@pytest.mark.parametrize('task_type', ROOM_TASK_TYPES['kitchen'])
def test_drafts_follow_the_rules(kitchen, task_type: str) -> None:
    for seed in range(3):
        draft = sample(kitchen, task_type, np.random.default_rng(seed))
        if draft is None:
            continue
        p, ids = draft.pddl, draft.ids
        obj = kitchen.get(ids['obj'])
        assert obj.object_type == p.object_target and obj.kind.pickupable
        parent = kitchen.get(ids['parent'])
        assert parent.object_type == p.parent_target
        assert p.parent_target not in NOT_A_PARENT
        held = p.mrecep_target or (obj.object_type if not p.object_sliced else
                                   obj.object_type + 'Sliced')
        assert accepts(p.parent_target, held)
        if p.object_sliced:
            assert kitchen.get(ids['knife']).object_type in ('Knife', 'ButterKnife')
        if 'appliance' in ids:
            assert p.parent_target != kitchen.get(ids['appliance']).object_type
        met, _ = goal_conditions(task_type, p, kitchen, None)
        assert met == 0
        return
    pytest.fail(f'no {task_type} draft in the kitchen')


def test_look_at_needs_a_lamp() -> None:
    kitchen = procedural.scene_for('train', 0, 0)
    assert not any(o.object_type in ('DeskLamp', 'FloorLamp') for o in kitchen.objects.values())
    assert sample(kitchen, 'look_at_obj_in_light', np.random.default_rng(0)) is None
    living = procedural.scene_for('train', 27, 0)
    draft = sample(living, 'look_at_obj_in_light', np.random.default_rng(0))
    assert draft is not None and draft.pddl.toggle_target in ('DeskLamp', 'FloorLamp')
    lamps = [o for o in living.objects.values() if o.object_type == draft.pddl.toggle_target]
    assert set(draft.scene_changes) == {o.object_id for o in lamps}
    assert all(v == {'is_toggled': False} for v in draft.scene_changes.values())


def test_every_type_can_be_forced_sliced_or_whole(kitchen) -> None:
    for task_type in ('pick_heat_then_place_in_recep', 'pick_cool_then_place_in_recep'):
        sliced = sample(kitchen, task_type, np.random.default_rng(1), sliced=True)
        whole = sample(kitchen, task_type, np.random.default_rng(1), sliced=False)
        assert sliced is not None and sliced.pddl.object_sliced
        assert whole is not None and not whole.pddl.object_sliced
    assert set(TASK_TYPES) == {t for types in ROOM_TASK_TYPES.values() for t in types}


def _capacity(scene, recep_id: str) -> int:  # type: ignore[no-untyped-def]
    n = 0
    while n < 40 and fits(scene, recep_id, [(0.2, 0.2, 0.1)] * (n + 1)):
        n += 1
    return n


def test_fits_counts_what_is_already_there() -> None:
    b = room(12, 12)
    table = b.add('SideTable', cells(4, 4, 6, 6), height=0.6)
    empty = b.build(Pose(1, 1, 0, 30))
    b.add('Book', (1.0, 1.0, 1.22, 1.16), z0=0.601, parent=table.object_id)
    with_book = b.build(Pose(1, 1, 0, 30))
    free = _capacity(empty, table.object_id)
    assert 1 <= free < 40
    assert _capacity(with_book, table.object_id) < free


def test_piece_size_splits_the_long_side() -> None:
    b = room(8, 8)
    bread = b.add('Bread', (0.5, 0.5, 0.78, 0.64), z0=0.0)
    sx, sy, _ = piece_size(b.build(Pose(1, 1, 0, 30)).get(bread.object_id))
    assert sx == pytest.approx(0.28 / 6 - 0.005) and sy == pytest.approx(0.14)


def test_visibility_opens_containers_and_needs_a_reachable_view() -> None:
    b = room(24, 8)
    fridge = b.add('Fridge', cells(2, 5, 5, 8), height=1.8, facing_deg=180)
    inside = b.add('Apple', (0.7, 1.5, 0.78, 1.58), z0=0.9, parent=fridge.object_id)
    for j in range(8):  # a wall of cabinets cuts the room in two at i = 10
        b.add('Cabinet', cells(10, j, 11, j + 1), height=2.4, facing_deg=90)
    far_table = b.add('SideTable', cells(20, 3, 22, 5), height=0.6)
    far = b.add('Apple', (5.1, 1.0, 5.18, 1.08), z0=0.601, parent=far_table.object_id)
    vis = Visibility(b.build(Pose(4, 2, 0, 30)))
    assert vis(inside.object_id), 'hidden in a closed fridge, seen once it is open'
    assert not vis(far.object_id), 'behind the wall: no reachable cell sees it'
