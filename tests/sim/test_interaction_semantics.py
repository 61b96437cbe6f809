"""Interaction semantics: target choice, visibility distance, door clearance, acceptance,
heat / cool / clean / slice / toggle, pick-up and put, hidden contents."""

from __future__ import annotations

import numpy as np
import pytest
from simtest_helpers import cells, mask_of, room, start

from amslam_sim.world.scene import Pose
from amslam_sim.world.shapes import DRAWER_SLIDE_M


def kitchen():
    """A 4 m x 4 m test kitchen; returns (builder, objects by short name)."""
    b = room(16, 16)
    o = {}
    o['fridge'] = b.add('Fridge', cells(5, 13, 8, 16), height=1.8, facing_deg=180)
    o['milk'] = b.add('Apple', (1.45, 3.2, 1.53, 3.28), z0=0.121, parent=o['fridge'].object_id)
    o['table'] = b.add('DiningTable', cells(5, 5, 9, 8), height=0.75)
    tid = o['table'].object_id
    o['apple'] = b.add('Apple', (1.30, 1.30, 1.38, 1.38), z0=0.751, parent=tid)
    o['tomato'] = b.add('Tomato', (1.60, 1.30, 1.70, 1.40), z0=0.751, parent=tid)
    o['knife'] = b.add('Knife', (1.30, 1.60, 1.56, 1.63), z0=0.751, parent=tid)
    o['mug'] = b.add('Mug', (1.75, 1.55, 1.85, 1.63), z0=0.751, parent=tid,
                     states={'is_dirty': True})
    o['lamp'] = b.add('DeskLamp', (2.0, 1.6, 2.18, 1.78), z0=0.751, parent=tid)
    o['counter'] = b.add('CounterTop', cells(9, 0, 16, 3), height=0.9)
    cid = o['counter'].object_id
    o['microwave'] = b.add('Microwave', (2.3, 0.15, 2.75, 0.5), z0=0.901, height=0.3,
                           parent=cid)
    o['sink'] = b.add('SinkBasin', (3.0, 0.12, 3.45, 0.5), z0=0.901, height=0.15, parent=cid)
    o['faucet'] = b.add('Faucet', (3.2, -0.05, 3.26, 0.12), z0=0.901, height=0.26, parent=cid,
                        controls=o['sink'].object_id)
    o['burner'] = b.add('StoveBurner', (3.55, 0.2, 3.75, 0.4), z0=0.901, height=0.02,
                        parent=cid)
    o['knob'] = b.add('StoveKnob', (3.6, 0.62, 3.64, 0.65), z0=0.86, height=0.03, parent=cid,
                      controls=o['burner'].object_id)
    o['cabinet'] = b.add('Cabinet', cells(0, 8, 3, 10), height=0.8, facing_deg=90)
    o['cup'] = b.add('Cup', (0.2, 2.0, 0.28, 2.08), z0=0.061, parent=o['cabinet'].object_id)
    o['safe'] = b.add('Safe', cells(13, 12, 15, 14), height=0.5, facing_deg=270)
    return b, o


AT_TABLE = Pose(6, 3, 0, 30)      # south of the table, facing it
AT_COUNTER = Pose(11, 5, 180, 45)  # north of the counter, facing it


@pytest.fixture()
def world():
    b, o = kitchen()
    return start(b, AT_TABLE), o


def test_iou_picks_the_best_overlap(world) -> None:
    sim, o = world
    apple, tomato = mask_of(sim, o['apple'].object_id), mask_of(sim, o['tomato'].object_id)
    both = apple | tomato
    r = sim.step('PickupObject', both)
    bigger = 'tomato' if tomato.sum() > apple.sum() else 'apple'
    assert r.success and r.target == o[bigger].object_id


def test_objects_without_the_affordance_are_skipped(world) -> None:
    sim, o = world
    table, apple = sim.object_mask(o['table'].object_id), mask_of(sim, o['apple'].object_id)
    r = sim.step('PickupObject', table | apple)       # the table has the larger IoU
    assert r.success and r.target == o['apple'].object_id


def test_mask_on_nothing_useful_is_a_bad_interact_mask(world) -> None:
    sim, o = world
    r = sim.step('PickupObject', sim.object_mask(o['table'].object_id))
    assert not r.success and r.message.startswith('bad interact mask')
    assert r.state.failure_count == 1 and r.state.step_count == 1


def test_visibility_distance_limits_interaction(world) -> None:
    sim, o = world
    sim.set_agent_pose(Pose(6, 12, 180, 30))           # north of the table, 1.6 m from the apple
    far = sim.visible_objects(max_distance_m=10.0)[o['apple'].object_id]
    assert far > 1.5
    r = sim.step('PickupObject', mask_of(sim, o['apple'].object_id))
    assert not r.success and 'visibility distance' in r.message
    sim.set_agent_pose(AT_TABLE)
    assert sim.step('PickupObject', mask_of(sim, o['apple'].object_id)).success


@pytest.mark.parametrize('row, ok', [(12, False), (11, False), (10, True)])
def test_fridge_door_needs_two_cells_of_clearance(row: int, ok: bool) -> None:
    b, o = kitchen()
    sim = start(b, Pose(6, row, 0, 30 if row < 12 else 15))
    r = sim.step('OpenObject', mask_of(sim, o['fridge'].object_id))
    assert r.success is ok
    if not ok:
        assert 'sweep' in r.message and '2 cells' in r.message and 'back up' in r.message


@pytest.mark.parametrize('col, ok', [(3, False), (4, True)])
def test_cabinet_door_needs_one_cell_of_clearance(col: int, ok: bool) -> None:
    b, o = kitchen()
    sim = start(b, Pose(col, 9, 270, 45))
    r = sim.step('OpenObject', mask_of(sim, o['cabinet'].object_id))
    assert r.success is ok, r.message
    if not ok:
        assert 'sweep' in r.message and '1 cell ' in r.message


def test_open_door_blocks_the_cells_it_stands_in() -> None:
    b, o = kitchen()
    sim = start(b, Pose(6, 10, 0, 30))
    grid, origin = sim.navigable_grid()
    assert grid[5 - origin[0], 12 - origin[1]]
    assert sim.step('OpenObject', mask_of(sim, o['fridge'].object_id)).success
    grid, origin = sim.navigable_grid()
    assert not grid[5 - origin[0], 12 - origin[1]]   # the left door stands there now


def test_closed_receptacle_hides_its_contents_until_opened() -> None:
    b, o = kitchen()
    sim = start(b, Pose(6, 10, 0, 30))
    milk = o['milk'].object_id
    assert not sim.object_mask(milk).any()
    assert sim.step('OpenObject', mask_of(sim, o['fridge'].object_id)).success
    assert sim.object_mask(milk).any()
    assert sim.step('PickupObject', mask_of(sim, milk)).success


def test_put_needs_acceptance_and_an_open_receptacle() -> None:
    b, o = kitchen()
    sim = start(b, AT_TABLE)
    assert sim.step('PickupObject', mask_of(sim, o['apple'].object_id)).success
    sim.set_agent_pose(Pose(12, 10, 90, 30))
    r = sim.step('PutObject', mask_of(sim, o['safe'].object_id))
    assert not r.success and 'Safe does not accept Apple' in r.message
    sim.set_agent_pose(Pose(6, 10, 0, 30))
    r = sim.step('PutObject', mask_of(sim, o['fridge'].object_id))
    assert not r.success and 'closed' in r.message
    assert sim.step('OpenObject', mask_of(sim, o['fridge'].object_id)).success
    r = sim.step('PutObject', mask_of(sim, o['fridge'].object_id))
    assert r.success and sim.state.held_object is None
    apple = sim.scene.get(o['apple'].object_id)
    assert apple.parent == o['fridge'].object_id and apple.parent_receptacles == [apple.parent]
    inner = sim.scene.get(o['fridge'].object_id).closed_bbox
    assert all(inner.lo[k] - 1e-6 <= apple.bbox.lo[k] and apple.bbox.hi[k] <= inner.hi[k] + 1e-6
               for k in range(3))
    assert sim.object_mask(apple.object_id).any()      # visible where it was put


def test_picked_up_objects_leave_the_render(world) -> None:
    sim, o = world
    apple = o['apple'].object_id
    assert sim.step('PickupObject', mask_of(sim, apple)).success
    assert not sim.object_mask(apple).any()
    assert sim.state.held_object == apple and sim.state.held_type == 'Apple'
    r = sim.step('PickupObject', mask_of(sim, o['tomato'].object_id))
    assert not r.success and 'already holding' in r.message


def test_put_without_holding_fails(world) -> None:
    sim, o = world
    r = sim.step('PutObject', sim.object_mask(o['table'].object_id))
    assert not r.success and 'not holding' in r.message


def test_heat_in_a_closed_microwave() -> None:
    b, o = kitchen()
    sim = start(b, AT_TABLE)
    assert sim.step('PickupObject', mask_of(sim, o['apple'].object_id)).success
    sim.set_agent_pose(Pose(10, 5, 180, 45))
    mw = o['microwave'].object_id
    assert sim.step('OpenObject', mask_of(sim, mw)).success
    r = sim.step('ToggleObjectOn', mask_of(sim, mw))
    assert not r.success and 'close it' in r.message
    assert sim.step('PutObject', mask_of(sim, mw)).success
    assert sim.step('CloseObject', mask_of(sim, mw)).success
    assert not sim.scene.get(o['apple'].object_id).is_heated
    assert sim.step('ToggleObjectOn', mask_of(sim, mw)).success
    assert sim.scene.get(o['apple'].object_id).is_heated
    assert sim.step('ToggleObjectOff', mask_of(sim, mw)).success
    assert sim.step('OpenObject', mask_of(sim, mw)).success
    assert sim.step('PickupObject', mask_of(sim, o['apple'].object_id)).success


def test_cool_when_the_fridge_closes() -> None:
    b, o = kitchen()
    sim = start(b, AT_TABLE)
    assert sim.step('PickupObject', mask_of(sim, o['tomato'].object_id)).success
    sim.set_agent_pose(Pose(6, 10, 0, 30))
    fridge = o['fridge'].object_id
    assert sim.step('OpenObject', mask_of(sim, fridge)).success
    assert sim.step('PutObject', mask_of(sim, fridge)).success
    assert not sim.scene.get(o['tomato'].object_id).is_cooled
    assert sim.step('CloseObject', mask_of(sim, fridge)).success
    assert sim.scene.get(o['tomato'].object_id).is_cooled
    assert sim.scene.get(o['milk'].object_id).is_cooled


def test_clean_in_the_sink_with_running_water() -> None:
    b, o = kitchen()
    sim = start(b, AT_TABLE)
    mug = o['mug'].object_id
    assert sim.scene.get(mug).is_dirty
    assert sim.step('PickupObject', mask_of(sim, mug)).success
    sim.set_agent_pose(AT_COUNTER)
    assert sim.step('PutObject', mask_of(sim, o['sink'].object_id)).success
    assert not sim.scene.get(mug).is_clean
    assert sim.step('ToggleObjectOn', mask_of(sim, o['faucet'].object_id)).success
    m = sim.scene.get(mug)
    assert m.is_clean and not m.is_dirty
    assert sim.step('ToggleObjectOff', mask_of(sim, o['faucet'].object_id)).success
    assert sim.step('PickupObject', mask_of(sim, mug)).success


def test_put_into_running_sink_cleans_at_once() -> None:
    b, o = kitchen()
    sim = start(b, AT_COUNTER)
    assert sim.step('ToggleObjectOn', mask_of(sim, o['faucet'].object_id)).success
    sim.set_agent_pose(AT_TABLE)
    assert sim.step('PickupObject', mask_of(sim, o['apple'].object_id)).success
    sim.set_agent_pose(AT_COUNTER)
    assert sim.step('PutObject', mask_of(sim, o['sink'].object_id)).success
    assert sim.scene.get(o['apple'].object_id).is_clean


def test_slice_needs_a_knife_and_makes_pieces(world) -> None:
    sim, o = world
    apple = o['apple'].object_id
    r = sim.step('SliceObject', mask_of(sim, apple))
    assert not r.success and 'Knife' in r.message
    assert sim.step('PickupObject', mask_of(sim, o['knife'].object_id)).success
    r = sim.step('SliceObject', mask_of(sim, apple))
    assert r.success
    assert apple not in sim.scene.objects
    pieces = sim.scene.of_type('AppleSliced')
    assert len(pieces) == 4
    assert all(p.is_sliced and p.parent == o['table'].object_id for p in pieces)
    assert all(p.object_id.startswith(apple + '|AppleSliced_') for p in pieces)
    table = {v.object_id for v in sim.instance_table().values()}
    assert {p.object_id for p in pieces} <= table
    assert any(sim.object_mask(p.object_id).any() for p in pieces)
    r = sim.step('SliceObject', mask_of(sim, o['tomato'].object_id))
    assert r.success and len(sim.scene.of_type('TomatoSliced')) == 4


def test_toggle_lamp_and_stove(world) -> None:
    sim, o = world
    lamp = o['lamp'].object_id
    assert sim.step('ToggleObjectOn', mask_of(sim, lamp)).success
    assert sim.scene.get(lamp).is_toggled
    r = sim.step('ToggleObjectOn', mask_of(sim, lamp))
    assert not r.success and 'already on' in r.message
    assert sim.step('ToggleObjectOff', mask_of(sim, lamp)).success
    assert not sim.scene.get(lamp).is_toggled
    sim.set_agent_pose(Pose(14, 4, 180, 60))
    assert sim.step('ToggleObjectOn', mask_of(sim, o['knob'].object_id)).success
    assert sim.scene.get(o['burner'].object_id).is_toggled


def test_open_and_close_twice_fail_with_reasons() -> None:
    b, o = kitchen()
    sim = start(b, Pose(12, 10, 90, 30))
    safe = o['safe'].object_id
    r = sim.step('CloseObject', mask_of(sim, safe))
    assert not r.success and 'already closed' in r.message
    assert sim.step('OpenObject', mask_of(sim, safe)).success
    r = sim.step('OpenObject', mask_of(sim, safe))
    assert not r.success and 'already open' in r.message


def test_drawer_contents_slide_out_with_it() -> None:
    b = room(16, 16)
    dresser = b.add('Dresser', cells(4, 14, 10, 16), height=0.9, facing_deg=180)
    y0 = dresser.closed_bbox.lo[1]                    # the dresser's front (it faces south)
    drawer = b.add('Drawer', (1.0, y0, 1.9, y0 + 0.45), z0=0.6, height=0.2,
                   facing_deg=180, blocks_floor=True)
    s = drawer.surfaces[0]
    pen = b.add('Pen', (s.x0 + 0.1, s.y0 + 0.05, s.x0 + 0.24, s.y0 + 0.062), z0=s.z + 0.001,
                parent=drawer.object_id)
    sim = start(b, Pose(6, 11, 0, 45))
    before = sim.scene.get(pen.object_id).bbox
    assert not sim.object_mask(pen.object_id).any()
    assert sim.step('OpenObject', mask_of(sim, drawer.object_id)).success
    after = sim.scene.get(pen.object_id).bbox
    assert np.isclose(before.lo[1] - after.lo[1], DRAWER_SLIDE_M)
    assert sim.object_mask(pen.object_id).any()
    assert sim.step('PickupObject', mask_of(sim, pen.object_id)).success


def test_picking_up_floor_clutter_frees_its_cell() -> None:
    b = room(12, 12)
    ball = b.add('BasketBall', (1.13, 1.88, 1.37, 2.12), z0=0.0, height=0.24)
    sim = start(b, Pose(5, 6, 0, 45))
    grid, origin = sim.navigable_grid()
    assert not grid[5 - origin[0], 8 - origin[1]]
    r = sim.step('MoveAhead')
    assert r.success
    r = sim.step('MoveAhead')
    assert not r.success and 'BasketBall' in r.message
    assert sim.step('PickupObject', mask_of(sim, ball.object_id)).success
    assert sim.step('MoveAhead').success


@pytest.mark.parametrize('half', ['upper', 'lower'])
def test_put_goes_where_the_mask_points(half: str) -> None:
    b = room(16, 16)
    shelf = b.add('Shelf', cells(4, 14, 8, 16), height=1.6, facing_deg=180, levels=3)
    table = b.add('DiningTable', cells(9, 8, 12, 10), height=0.75)
    b.add('Book', (2.35, 2.0, 2.57, 2.16), z0=0.751, parent=table.object_id)
    sim = start(b, Pose(10, 6, 0, 30))
    book = sim.scene.of_type('Book')[0].object_id
    assert sim.step('PickupObject', mask_of(sim, book)).success
    sim.set_agent_pose(Pose(6, 11, 0, 0))
    top = max(s.z for s in sim.scene.get(shelf.object_id).surfaces)
    seen = mask_of(sim, shelf.object_id)
    mask = np.zeros_like(seen)
    rows = slice(0, 150) if half == 'upper' else slice(150, 300)
    mask[rows] = seen[rows]
    assert sim.step('PutObject', mask).success
    z = sim.scene.get(book).bbox.lo[2]
    assert (z > top - 0.01) is (half == 'upper')          # on top only when aimed at the top
