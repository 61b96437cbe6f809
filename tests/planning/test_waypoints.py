"""Waypoint rules: back-up per class, fallbacks, rotation choice, ablations, typed errors."""

import numpy as np
import pytest

from amslam_common.vocabulary import NAVIGABLE_CHANNEL, map_channel
from amslam_mapping.neural_slam import SemanticMap
from amslam_mapping.observations import Detection
from amslam_mapping.small_objects import SmallObjectStore
from amslam_planning.errors import NoPathError, NotObservedError, UnknownClassError
from amslam_planning.waypoints import (
    WaypointConfig,
    WaypointGenerator,
    best_rotation,
    known_type_set,
    view_angle_deg,
)

AGENT = (18, 18, 0)


def room(objects=(), holes=()):
    """Navigable rows/cols 5..30; objects = [(type, rows, cols)] slices; holes not navigable."""
    conf = np.zeros((21, 37, 37), dtype=np.float32)
    conf[NAVIGABLE_CHANNEL, 5:31, 5:31] = 1.0
    for r, c in holes:
        conf[NAVIGABLE_CHANNEL, r, c] = 0.0
    for t, rows, cols in objects:
        conf[map_channel(t), rows, cols] = 1.0
        conf[NAVIGABLE_CHANNEL, rows, cols] = 0.0
    return SemanticMap.from_confidences(conf)


def gen(m, store=None, **cfg):
    store = SmallObjectStore() if store is None else store
    return WaypointGenerator(m, store, WaypointConfig(**cfg))


def sighting(store, t, pose, h=30, area=50, conf=0.95):
    m = np.zeros((20, 20), dtype=bool)
    m.flat[:area] = True
    store.observe(pose, h, [Detection(t, m, conf)])


TOP = (slice(3, 5), slice(17, 20))  # an object just above the room's top row (row 5)


@pytest.mark.parametrize('cls, steps', [('Fridge', 3), ('Cabinet', 2), ('Drawer', 2),
                                        ('CounterTop', 1), ('Sink', 1), ('Dresser', 1)])
def test_backup_per_class(cls, steps):
    wp = gen(room([(cls, *TOP)])).waypoint(cls, agent_pose=AGENT)
    assert wp.source == 'object_map'
    assert wp.object_cell == (4, 18)  # tie among the 6 cells -> nearest to the agent
    assert wp.approach_cell == (5, 18)
    assert (wp.row, wp.col, wp.rot) == (5 + steps, 18, 0)
    assert wp.backup_requested == wp.backup_used == steps
    assert f'backed up {steps} of {steps}' in wp.reason


def test_backup_falls_back_to_fewer_steps():
    # An obstacle two cells behind the approach cell: only 1 of the fridge's 3 steps fits.
    narrow = (slice(3, 5), slice(18, 19))  # one column wide: (5, 18) is the only square-on cell
    wp = gen(room([('Fridge', *narrow)], holes=[(7, 18)])).waypoint('Fridge', agent_pose=AGENT)
    assert (wp.row, wp.col, wp.rot) == (6, 18, 0)
    assert (wp.backup_requested, wp.backup_used) == (3, 1)
    assert 'not navigable' in wp.reason
    # A wide fridge: an equally square-on approach cell with a free line behind it wins instead.
    wp = gen(room([('Fridge', *TOP)], holes=[(7, 18)])).waypoint('Fridge', agent_pose=AGENT)
    assert wp.approach_cell in ((5, 17), (5, 19)) and wp.backup_used == 3
    # Directly behind blocked (given as a raw navigable grid, since post-processing would also
    # drop the approach cell): no back-up at all.
    m = room([('Fridge', *narrow)])
    nav = m.navigable_confidence() > 0.5
    nav[6, 18] = False
    wp = gen(m).waypoint('Fridge', agent_pose=AGENT, navigable=nav)
    assert (wp.row, wp.col, wp.backup_used) == (5, 18, 0)
    # With post-processing the approach cell (2 navigable neighbours) is dropped too, and the
    # next nearest cell is used with its full back-up.
    wp = gen(room([('Fridge', *narrow)], holes=[(6, 18)])).waypoint('Fridge', agent_pose=AGENT)
    assert wp.approach_cell in ((5, 17), (5, 19)) and wp.backup_used == 3


def test_no_backup_ablation():
    wp = gen(room([('Fridge', *TOP)]), use_backup=False).waypoint('Fridge', agent_pose=AGENT)
    assert (wp.row, wp.col, wp.rot, wp.backup_used) == (5, 18, 0, 0)


@pytest.mark.parametrize('cells, expect', [
    ((slice(17, 20), slice(31, 33)), (18, 29, 90)),   # right of the room: face right
    ((slice(17, 20), slice(3, 5)), (18, 6, 270)),     # left: face left
    ((slice(31, 33), slice(17, 20)), (29, 18, 180)),  # below: face down
])
def test_rotation_faces_the_object(cells, expect):
    wp = gen(room([('Desk', *cells)])).waypoint('Desk', agent_pose=AGENT)
    assert (wp.row, wp.col, wp.rot) == expect
    assert view_angle_deg(wp.approach_cell, wp.object_cell, wp.rot) == 0


def test_best_rotation_and_ties():
    assert best_rotation((5, 5), (5, 9)) == 90
    assert best_rotation((5, 5), (4, 9)) == 90  # 14 deg off right beats 76 deg off up
    # Exact diagonal: 0 and 270 tie at 45 deg -> fewer turns from the current rotation.
    assert best_rotation((5, 5), (4, 4), current_rot=90) == 0
    assert best_rotation((5, 5), (4, 4), current_rot=180) == 270
    assert best_rotation((5, 5), (4, 4)) == 0


def test_approach_cell_must_be_reachable():
    m = room([('Fridge', *TOP)])
    conf = m.confidences.copy()
    conf[NAVIGABLE_CHANNEL, 10, :] = 0.0  # a wall across the room below the fridge
    conf[NAVIGABLE_CHANNEL, 10:14, 5:31] = 0.0
    wp = gen(SemanticMap.from_confidences(conf)).waypoint('Fridge', agent_pose=AGENT)
    # Rows 5..9 are cut off: the nearest reachable navigable cell is on row 14.
    assert wp.approach_cell == (14, 18) and wp.rot == 0
    without_agent = gen(SemanticMap.from_confidences(conf)).waypoint('Fridge')
    assert without_agent.approach_cell[0] == 5


def test_small_object_from_best_sighting():
    store = SmallObjectStore()
    sighting(store, 'Apple', (10, 12, 90), h=45, area=40)
    sighting(store, 'Apple', (20, 20, 0), h=30, area=10)
    wp = gen(room([('Fridge', *TOP)]), store).waypoint('Apple', 'Fridge', agent_pose=AGENT)
    assert wp.source == 'instance_mask' and not wp.via_container
    assert (wp.row, wp.col, wp.rot, wp.horizon_hint, wp.mask_area) == (10, 12, 90, 45, 40)
    assert '40 px' in wp.reason


def test_small_object_container_fallback():
    wp = gen(room([('Fridge', *TOP)])).waypoint('Apple', 'Fridge', agent_pose=AGENT)
    assert wp.via_container and wp.target == 'Apple' and wp.resolved_type == 'Fridge'
    assert (wp.row, wp.col, wp.rot) == (8, 18, 0)  # the fridge's own waypoint
    assert 'container Fridge' in wp.reason and wp.notes
    # A small container (Microwave) comes from its sighting.
    store = SmallObjectStore()
    sighting(store, 'Microwave', (12, 25, 270))
    wp = gen(room(), store).waypoint('Mug', 'Microwave', agent_pose=AGENT)
    assert (wp.resolved_type, wp.source, wp.pose) == ('Microwave', 'instance_mask', (12, 25, 270))


def test_instance_mask_ablation_uses_container_only():
    store = SmallObjectStore()
    sighting(store, 'Apple', (10, 12, 90))
    g = gen(room([('Fridge', *TOP)]), store, use_instance_masks=False)
    wp = g.waypoint('Apple', 'Fridge', agent_pose=AGENT)
    assert wp.resolved_type == 'Fridge' and wp.source == 'object_map'
    with pytest.raises(NotObservedError):
        g.waypoint('Apple', agent_pose=AGENT)


def test_object_map_ablation_uses_sightings_for_large():
    store = SmallObjectStore()
    g = gen(room([('Fridge', *TOP)]), store, use_object_map=False)
    with pytest.raises(NotObservedError):
        g.waypoint('Fridge', agent_pose=AGENT)
    sighting(store, 'Fridge', (9, 18, 0), h=15)
    wp = g.waypoint('Fridge', agent_pose=AGENT)
    assert (wp.source, wp.pose, wp.backup_used) == ('instance_mask', (9, 18, 0), 0)


def test_large_class_missing_from_map_falls_back_to_sighting():
    store = SmallObjectStore()
    sighting(store, 'SinkBasin', (20, 8, 270))
    wp = gen(room(), store).waypoint('Sink', agent_pose=AGENT)
    assert wp.source == 'instance_mask' and wp.pose == (20, 8, 270)
    assert any('not on the semantic map' in n for n in wp.notes)
    with pytest.raises(NotObservedError):
        gen(room(), store, large_fallback_to_masks=False).waypoint('Sink', agent_pose=AGENT)


def test_typed_errors():
    g = gen(room([('Fridge', *TOP)]))
    for bad in ('', 'Floor', 'apple', 'Wall', 'Not A Class'):
        with pytest.raises(UnknownClassError):
            g.waypoint(bad)
    with pytest.raises(UnknownClassError):
        g.waypoint('Apple', container='Ceiling')
    with pytest.raises(NotObservedError, match='Apple'):
        g.waypoint('Apple', agent_pose=AGENT)
    with pytest.raises(NotObservedError, match='Bed'):
        g.waypoint('Apple', 'Bed', agent_pose=AGENT)
    strict = gen(room([('Fridge', *TOP)]), known_types=known_type_set({'Fridge', 'Apple'}))
    with pytest.raises(UnknownClassError):
        strict.waypoint('Banana')
    # Agent boxed in: the fridge is on the map but nothing is reachable.
    boxed = room([('Fridge', *TOP)], holes=[(17, 18), (19, 18), (18, 17), (18, 19)])
    with pytest.raises(NoPathError, match='Fridge'):
        gen(boxed).waypoint('Fridge', agent_pose=AGENT)
