"""Goal conditions on hand-built states: every task type, sliced variants, partial progress."""

from __future__ import annotations

import pytest
from simtest_helpers import cells, room

from amslam_sim.benchmark.goals import GoalStatus, containers, goal_conditions, matches, target_type
from amslam_sim.benchmark.registry import PddlParams
from amslam_sim.world.scene import Pose, Scene, SceneObject


def world() -> tuple[Scene, dict[str, SceneObject]]:
    b = room(16, 16)
    o: dict[str, SceneObject] = {}
    o['table'] = b.add('DiningTable', cells(5, 5, 9, 8), height=0.75)
    t = o['table'].object_id
    o['apple'] = b.add('Apple', (1.30, 1.30, 1.38, 1.38), z0=0.751, parent=t)
    o['apple2'] = b.add('Apple', (1.50, 1.30, 1.58, 1.38), z0=0.751, parent=t)
    o['bowl'] = b.add('Bowl', (1.70, 1.30, 1.86, 1.46), z0=0.751, parent=t)
    o['counter'] = b.add('CounterTop', cells(9, 0, 16, 3), height=0.9)
    c = o['counter'].object_id
    o['sink'] = b.add('SinkBasin', (3.0, 0.12, 3.45, 0.5), z0=0.901, height=0.15, parent=c)
    o['microwave'] = b.add('Microwave', (2.3, 0.15, 2.75, 0.5), z0=0.901, height=0.3, parent=c)
    o['lamp'] = b.add('DeskLamp', (2.0, 1.6, 2.18, 1.78), z0=0.751, parent=t)
    o['lamp2'] = b.add('DeskLamp', (1.0, 1.6, 1.18, 1.78), z0=0.751, parent=t)
    o['fridge'] = b.add('Fridge', cells(5, 13, 8, 16), height=1.8, facing_deg=180)
    scene = b.build(Pose(6, 3, 0, 30))
    return scene, {k: scene.get(v.object_id) for k, v in o.items()}


def put(scene: Scene, obj: SceneObject, recep: SceneObject) -> None:
    obj.parent, obj.is_picked_up = recep.object_id, False


def slice_apple(scene: Scene, apple: SceneObject, n: int = 3) -> list[SceneObject]:
    pieces = []
    for k in range(n):
        piece = SceneObject(f'{apple.object_id}|AppleSliced_{k}', 'AppleSliced',
                            shape=list(apple.shape), parent=apple.parent, is_sliced=True)
        scene.add(piece)
        pieces.append(piece)
    scene.remove(apple.object_id)
    return pieces


SIMPLE = PddlParams('Apple', parent_target='CounterTop')


def test_simple_counts_one_condition() -> None:
    scene, o = world()
    assert goal_conditions('pick_and_place_simple', SIMPLE, scene, None) == (0, 1)
    put(scene, o['apple'], o['counter'])
    status = goal_conditions('pick_and_place_simple', SIMPLE, scene, None)
    assert status == (1, 1) and status.success


def test_any_instance_of_the_parent_type_counts() -> None:
    scene, _ = world()
    p = PddlParams('Apple', parent_target='DiningTable')
    assert goal_conditions('pick_and_place_simple', p, scene, None) == (1, 1)  # already there


def test_held_object_is_not_in_place() -> None:
    scene, o = world()
    put(scene, o['apple'], o['counter'])
    o['apple'].parent, o['apple'].is_picked_up = None, True
    assert goal_conditions('pick_and_place_simple', SIMPLE, scene, o['apple'].object_id) == (0, 1)


def test_containment_passes_through_movable_receptacles_only() -> None:
    scene, o = world()
    put(scene, o['bowl'], o['counter'])
    put(scene, o['apple'], o['bowl'])
    assert containers(scene, o['apple']) == [o['bowl'].object_id, o['counter'].object_id]
    assert goal_conditions('pick_and_place_simple', SIMPLE, scene, None) == (1, 1)
    put(scene, o['apple'], o['microwave'])  # the microwave stands on the counter: not "on" it
    assert containers(scene, o['apple']) == [o['microwave'].object_id]
    assert goal_conditions('pick_and_place_simple', SIMPLE, scene, None) == (0, 1)


def test_simple_sliced_adds_one_condition() -> None:
    scene, o = world()
    p = PddlParams('Apple', parent_target='CounterTop', object_sliced=True)
    assert goal_conditions('pick_and_place_simple', p, scene, None) == (0, 2)
    put(scene, o['apple'], o['counter'])  # a whole apple is not a slice
    assert goal_conditions('pick_and_place_simple', p, scene, None) == (0, 2)
    pieces = slice_apple(scene, o['apple2'])
    assert goal_conditions('pick_and_place_simple', p, scene, None) == (1, 2)
    put(scene, pieces[0], o['counter'])
    assert goal_conditions('pick_and_place_simple', p, scene, None) == (2, 2)


@pytest.mark.parametrize('placed, expected', [(0, 0), (1, 1), (2, 2)])
def test_pick_two_counts_the_best_receptacle(placed: int, expected: int) -> None:
    scene, o = world()
    p = PddlParams('Apple', parent_target='CounterTop')
    for name in ('apple', 'apple2')[:placed]:
        put(scene, o[name], o['counter'])
    assert goal_conditions('pick_two_obj_and_place', p, scene, None) == (expected, 2)


def test_pick_two_needs_both_in_one_receptacle() -> None:
    b = room(16, 16)
    c1 = b.add('CounterTop', cells(0, 0, 4, 3), height=0.9)
    c2 = b.add('CounterTop', cells(9, 0, 16, 3), height=0.9)
    a1 = b.add('Apple', (0.3, 0.3, 0.38, 0.38), z0=0.901, parent=c1.object_id)
    a2 = b.add('Apple', (2.5, 0.3, 2.58, 0.38), z0=0.901, parent=c2.object_id)
    a3 = b.add('Apple', (2.7, 0.3, 2.78, 0.38), z0=0.901, parent=c2.object_id)
    scene = b.build(Pose(6, 6, 0, 30))
    p = PddlParams('Apple', parent_target='CounterTop')
    assert goal_conditions('pick_two_obj_and_place', p, scene, None) == (2, 2)  # capped at 2
    scene.get(a3.object_id).parent = c1.object_id
    assert goal_conditions('pick_two_obj_and_place', p, scene, None) == (2, 2)
    scene.get(a2.object_id).parent = None
    scene.get(a3.object_id).parent = None
    assert goal_conditions('pick_two_obj_and_place', p, scene, None) == (1, 2)
    del a1


def test_pick_two_sliced_adds_two_conditions() -> None:
    scene, o = world()
    p = PddlParams('Apple', parent_target='CounterTop', object_sliced=True)
    assert goal_conditions('pick_two_obj_and_place', p, scene, None) == (0, 4)
    pieces = slice_apple(scene, o['apple'], n=1)
    assert goal_conditions('pick_two_obj_and_place', p, scene, None) == (1, 4)
    pieces += slice_apple(scene, o['apple2'], n=3)
    assert goal_conditions('pick_two_obj_and_place', p, scene, None) == (2, 4)
    put(scene, pieces[0], o['counter'])
    put(scene, pieces[1], o['counter'])
    assert goal_conditions('pick_two_obj_and_place', p, scene, None) == (4, 4)


def test_look_at_needs_the_object_in_hand_and_a_lamp_on_in_view() -> None:
    scene, o = world()
    p = PddlParams('Apple', toggle_target='DeskLamp')
    apple, lamp = o['apple'], o['lamp']
    assert goal_conditions('look_at_obj_in_light', p, scene, None, visible=set()) == (0, 2)
    apple.is_picked_up, apple.parent = True, None
    assert goal_conditions('look_at_obj_in_light', p, scene, apple.object_id, set()) == (1, 2)
    lamp.is_toggled = True
    assert goal_conditions('look_at_obj_in_light', p, scene, apple.object_id, set()) == (1, 2)
    assert goal_conditions('look_at_obj_in_light', p, scene, apple.object_id,
                           {o['lamp2'].object_id}) == (1, 2)  # the one seen is off
    assert goal_conditions('look_at_obj_in_light', p, scene, apple.object_id,
                           {lamp.object_id}) == (2, 2)
    assert goal_conditions('look_at_obj_in_light', p, scene, o['bowl'].object_id,
                           {lamp.object_id}) == (1, 2)  # the wrong object in hand
    assert goal_conditions('look_at_obj_in_light', p, scene, apple.object_id) == (2, 2)
    other = PddlParams('Apple', toggle_target='FloorLamp')
    assert goal_conditions('look_at_obj_in_light', other, scene, apple.object_id,
                           {lamp.object_id}) == (1, 2)


@pytest.mark.parametrize('task_type, state', [
    ('pick_clean_then_place_in_recep', 'is_clean'),
    ('pick_heat_then_place_in_recep', 'is_heated'),
    ('pick_cool_then_place_in_recep', 'is_cooled'),
])
def test_state_then_place_has_three_conditions(task_type: str, state: str) -> None:
    scene, o = world()
    p = PddlParams('Apple', parent_target='CounterTop')
    assert goal_conditions(task_type, p, scene, None) == (0, 3)
    setattr(o['apple2'], state, True)  # some apple changed, none in place
    assert goal_conditions(task_type, p, scene, None) == (1, 3)
    put(scene, o['apple'], o['counter'])  # another apple in place, not changed
    assert goal_conditions(task_type, p, scene, None) == (2, 3)
    setattr(o['apple'], state, True)
    assert goal_conditions(task_type, p, scene, None) == (3, 3)


def test_heat_sliced_adds_one_condition() -> None:
    scene, o = world()
    p = PddlParams('Apple', parent_target='CounterTop', object_sliced=True)
    assert goal_conditions('pick_heat_then_place_in_recep', p, scene, None) == (0, 4)
    o['apple'].is_heated = True  # a heated whole apple is not a heated slice
    put(scene, o['apple'], o['counter'])
    assert goal_conditions('pick_heat_then_place_in_recep', p, scene, None) == (0, 4)
    piece = slice_apple(scene, o['apple2'])[0]
    piece.is_heated = True
    assert goal_conditions('pick_heat_then_place_in_recep', p, scene, None) == (2, 4)
    put(scene, piece, o['counter'])
    assert goal_conditions('pick_heat_then_place_in_recep', p, scene, None) == (4, 4)


def test_movable_recep_three_conditions() -> None:
    scene, o = world()
    p = PddlParams('Apple', parent_target='CounterTop', mrecep_target='Bowl')
    apple, bowl = o['apple'], o['bowl']
    assert goal_conditions('pick_and_place_with_movable_recep', p, scene, None) == (0, 3)
    put(scene, apple, bowl)
    assert goal_conditions('pick_and_place_with_movable_recep', p, scene, None) == (1, 3)
    put(scene, apple, o['table'])
    put(scene, bowl, o['counter'])
    assert goal_conditions('pick_and_place_with_movable_recep', p, scene, None) == (1, 3)
    put(scene, apple, bowl)
    assert goal_conditions('pick_and_place_with_movable_recep', p, scene, None) == (3, 3)
    sliced = PddlParams('Apple', parent_target='CounterTop', mrecep_target='Bowl',
                        object_sliced=True)
    assert goal_conditions('pick_and_place_with_movable_recep', sliced, scene, None) == (1, 4)


def test_alfred_names_match_through_aliases_and_slices() -> None:
    assert matches('SinkBasin', 'Sink') and matches('SinkBasin', 'SinkBasin')
    assert matches('BathtubBasin', 'Bathtub')
    assert matches('AppleSliced', 'Apple') and matches('AppleSliced', 'AppleSliced')
    assert not matches('Apple', 'AppleSliced') and not matches('Pencil', 'Pen')
    assert target_type(PddlParams('Apple', object_sliced=True)) == 'AppleSliced'
    assert target_type(PddlParams('Egg', object_sliced=True)) == 'EggCracked'
    assert target_type(PddlParams('Bread')) == 'Bread'
    scene, o = world()
    o['apple'].parent = o['sink'].object_id
    p = PddlParams('Apple', parent_target='Sink')
    assert goal_conditions('pick_and_place_simple', p, scene, None) == (1, 1)


def test_unknown_task_type_fails_loudly() -> None:
    scene, _ = world()
    with pytest.raises(ValueError, match='unknown task type'):
        goal_conditions('pick_three', SIMPLE, scene, None)


def test_status_is_a_tuple_with_ratio() -> None:
    s = GoalStatus(1, 4)
    met, total = s
    assert (met, total) == (1, 4) and s.ratio == 0.25 and not s.success
