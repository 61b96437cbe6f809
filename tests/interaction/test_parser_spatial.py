"""The spatial container rule: synthetic receptacles, and hand-picked objects of floor plans."""

from __future__ import annotations

import pytest

from amslam_interaction.parsers import alfred_spatial as spatial
from amslam_interaction.parsers import labels
from amslam_interaction.parsers.alfred_spatial import Receptacle, standing_on
from amslam_sim.alfred import data as alfred_data

needs_data = pytest.mark.skipif(not alfred_data.has_data(), reason='ALFRED data directory missing')
N = labels.NO_CONTAINER

SCENE = spatial.receptacles_from_ids([
    'TVStand|+00.00|+00.00|+00.00', 'Cabinet|+00.10|+00.40|+00.00',
    'Sink|+03.00|+00.80|+00.00|SinkBasin', 'CounterTop|+03.60|+00.90|+00.00',
    'Shelf|+00.00|+01.60|+00.00',
])


def test_receptacles_from_ids_read_types_and_positions() -> None:
    assert Receptacle('SinkBasin', (3.0, 0.8, 0.0)) in SCENE
    assert {r.object_type for r in SCENE} == {'TVStand', 'Cabinet', 'SinkBasin', 'CounterTop',
                                              'Shelf'}
    assert spatial.receptacles_from_ids(['B|1|1|1', 'A|0|0|0']) == spatial.receptacles_from_ids(
        ['A|0|0|0', 'B|1|1|1'])


def test_standing_on_nearest_open_receptacle_below() -> None:
    # The cabinet is nearer but closed; the shelf is nearer still but 1.3 m above the object.
    assert standing_on((0.15, 0.30, 0.1), 0.0, SCENE) == 'TVStand'
    assert standing_on((3.2, 0.95, 0.0), 0.0, SCENE) == 'SinkBasin'
    assert standing_on((3.5, 0.95, 0.0), 0.0, SCENE) == 'CounterTop'


def test_standing_on_floor_far_or_nothing() -> None:
    assert standing_on((0.2, 0.05, 0.0), 0.0, SCENE) is None  # on the floor
    assert standing_on((0.2, 1.05, 0.0), 1.0, SCENE) is None  # on the floor of a raised plan
    assert standing_on((1.5, 0.60, 0.0), 0.0, SCENE) is None  # more than REACH_M from any
    assert standing_on((0.0, 0.6, 0.0), 0.0, ()) is None
    # A receptacle at most ABOVE_M above the object still counts (a basin's rim).
    assert standing_on((3.0, 0.31, 0.0), 0.0, SCENE) == 'SinkBasin'
    assert standing_on((3.0, 0.29, 0.0), 0.0, SCENE) != 'SinkBasin'


def _plan_with_pickup(object_id: str) -> list[dict]:
    goto = {'discrete_action': {'action': 'GotoLocation', 'args': ['x']},
            'planner_action': {'action': 'GotoLocation'}}
    pick = {'discrete_action': {'action': 'PickupObject', 'args': []},
            'planner_action': {'action': 'PickupObject', 'objectId': object_id,
                               'coordinateObjectId': [object_id.split('|')[0], [0] * 6]}}
    return [goto, pick]


def test_navigation_target_uses_the_locator_only_when_the_plan_names_nothing() -> None:
    plan = _plan_with_pickup('Watch|+00.15|+00.30|+00.10')

    def where(object_id: str) -> str | None:
        return standing_on(spatial.thor_position(object_id), 0.0, SCENE)

    assert labels.navigation_target(plan, 0, where=where) == ('Watch', 'TVStand')
    assert labels.navigation_target(plan, 0) == ('Watch', N)
    off = labels.TargetRules(spatial_containers=False)
    assert labels.navigation_target(plan, 0, off, where) == ('Watch', N)
    plan[1]['planner_action']['coordinateReceptacleObjectId'] = ['Dresser', [0] * 6]
    assert labels.navigation_target(plan, 0, where=where) == ('Watch', 'Dresser')


def test_locator_without_a_scene_says_nothing() -> None:
    assert spatial.locator({'task_id': 't'})('Apple|+00.00|+01.00|+00.00') is None


# Hand-picked objects that the plans list in no receptacle, with what the instructions say.
HAND_PICKED = [
    ('FloorPlan201', 0.0017, 'Bowl|-02.77|+00.72|+06.13', 'TVStand'),  # "bowl from the TV stand"
    ('FloorPlan201', 0.0017, 'Watch|-02.26|+00.24|+06.05', 'TVStand'),  # "bottom shelf of TV stand"
    ('FloorPlan408', 0.0010, 'Plunger|-00.71|+00.00|+00.83', None),  # "the plunger on the floor"
    ('FloorPlan408', 0.0010, 'SoapBottle|-00.17|+00.52|-00.33', 'BathtubBasin'),  # "rim of the tub"
    ('FloorPlan7', 0.0, 'Knife|+00.18|+00.95|-01.36', 'SinkBasin'),  # "the knife on the sink"
    ('FloorPlan8', 0.0, 'Knife|+00.15|+00.95|-01.66', 'SinkBasin'),  # "the knife on the sink"
]


@needs_data
@pytest.mark.parametrize(('floor_plan', 'floor_y', 'object_id', 'expected'), HAND_PICKED)
def test_hand_picked_objects(floor_plan: str, floor_y: float, object_id: str,
                             expected: str | None) -> None:
    receptacles = spatial.floor_plan_receptacles(floor_plan)
    assert receptacles
    assert standing_on(spatial.thor_position(object_id), floor_y, receptacles) == expected


@needs_data
def test_missing_floor_plan_has_no_receptacles() -> None:
    assert spatial.floor_plan_receptacles('FloorPlan99999') == ()
