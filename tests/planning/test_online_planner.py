"""Online planner: waypoint + Dijkstra, with visited cells and sighting poses as free cells."""

import numpy as np
import pytest

from amslam_common.map_frame import step_pose
from amslam_common.vocabulary import NAVIGABLE_CHANNEL, map_channel
from amslam_mapping.neural_slam import SemanticMap
from amslam_mapping.observations import Detection
from amslam_mapping.small_objects import SmallObjectStore
from amslam_planning.errors import NoPathError, NotObservedError
from amslam_planning.online_planner import OnlinePlanner, free_cells
from amslam_planning.waypoints import WaypointGenerator


def make(store=None):
    conf = np.zeros((21, 37, 37), dtype=np.float32)
    conf[NAVIGABLE_CHANNEL, 5:31, 5:31] = 1.0
    conf[NAVIGABLE_CHANNEL, 12, 5:28] = 0.0  # a wall with a gap on the right
    conf[map_channel('Fridge'), 3:5, 17:20] = 1.0
    store = SmallObjectStore() if store is None else store
    return OnlinePlanner(WaypointGenerator(SemanticMap.from_confidences(conf), store))


def execute(free, pose, actions):
    for a in actions:
        nxt = step_pose(pose, a)
        if a == 'MoveAhead':
            assert free[nxt.row, nxt.col], nxt
        pose = nxt
    return pose


def test_plan_reaches_the_waypoint_around_a_wall():
    planner = make()
    plan = planner.plan('Fridge', None, (18, 18, 0))
    # The fridge spans cols 17..19; col 19 is square-on too and nearer the gap on the right.
    assert plan.waypoint.pose == (8, 19, 0)
    free = planner.generator.semantic_map.navigable()
    assert execute(free, (18, 18, 0), plan.actions) == (8, 19, 0)
    assert len(plan.actions) > 10 + 2  # the detour through the gap costs more than 10 moves


def test_sighting_pose_off_the_map_is_allowed_as_goal():
    store = SmallObjectStore()
    m = np.zeros((10, 10), dtype=bool)
    m[:5] = True
    store.observe((31, 20, 180), 45, [Detection('Apple', m, 0.99)])  # just outside the room
    planner = make(store)
    plan = planner.plan('Apple', 'Fridge', (18, 18, 0))
    assert plan.waypoint.pose == (31, 20, 180)
    free = free_cells(planner.generator.semantic_map.navigable(), extra=[(31, 20)])
    assert execute(free, (18, 18, 0), plan.actions) == (31, 20, 180)


def test_visited_cells_count_as_free():
    store = SmallObjectStore()
    m = np.ones((4, 4), dtype=bool)
    store.observe((33, 20, 0), 30, [Detection('Apple', m, 0.99)])
    planner = make(store)
    with pytest.raises(NoPathError, match='unreachable'):
        planner.plan('Apple', None, (18, 18, 0))
    plan = planner.plan('Apple', None, (18, 18, 0), visited=[(31, 20), (32, 20)])
    assert plan.actions[-1] in ('RotateLeft', 'RotateRight')  # arrives facing down, turns up


def test_errors_pass_through():
    with pytest.raises(NotObservedError):
        make().plan('Bed', None, (18, 18, 0))
