"""planner_node as a real process over a hand-made map: answers, error codes, keeps serving."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from tests.support.peer import Peer, alive_or_log, node_process, services_up, wait_for

pytestmark = pytest.mark.graph

FRIDGE = 10  # channel of Fridge in LARGE_TYPES


def room_map() -> np.ndarray:
    conf = np.zeros((21, 37, 37), dtype=np.float32)
    conf[20, 10:27, 10:27] = 1.0          # a 17 x 17 room around the start (18, 18)
    conf[20, 11:13, 16:20] = 0.0          # the fridge stands at rows 11-12, cols 16-19
    conf[FRIDGE, 11:13, 16:20] = 1.0
    return conf


@pytest.fixture(scope='module')
def planner(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Peer, Any, Any]]:
    from builtin_interfaces.msg import Time

    from amslam_mapping.map_messages import semantic_map_to_msg, store_to_msg
    from amslam_mapping.small_objects import ObjectObservation, SmallObjectStore
    from amslam_msgs.msg import AgentState, SmallObjectObservations
    from amslam_msgs.msg import SemanticMap as SemanticMapMsg

    logs = tmp_path_factory.mktemp('planner_node')
    with node_process(logs, 'amslam_planning', 'planner_node') as process:
        peer = Peer('planner_test')
        try:
            store = SmallObjectStore()
            store.restore([ObjectObservation('Apple', (16, 20, 90), 45, 120, 1.0)])
            state = AgentState(x=2.0, y=3.0, rotation=90, horizon=30, step_count=0)
            state.header.stamp = Time(sec=5)
            pubs = (peer.publisher(AgentState, '/amslam/agent_state'),
                    peer.publisher(SemanticMapMsg, '/amslam/semantic_map', latched=True),
                    peer.publisher(SmallObjectObservations, '/amslam/small_objects',
                                   latched=True))
            wait_for(lambda: services_up(peer, ['/amslam/plan_to_object'])
                     or alive_or_log(process, logs, 'planner_node'), 40, 'planner service')
            assert not alive_or_log(process, logs, 'planner_node')
            wait_for(lambda: pubs[0].get_subscription_count() > 0, 10, 'state subscription')
            pubs[0].publish(state)
            pubs[1].publish(semantic_map_to_msg(room_map(), Time(sec=5)))
            pubs[2].publish(store_to_msg(store, Time(sec=5)))
            yield peer, process, store, logs / 'planner_node.log'
        finally:
            peer.close()


def plan(peer: Peer, target: str, container: str = '', start: tuple[int, int, int] = (18, 18, 0),
         map_sec: int = 5, blocked: tuple[tuple[int, int, int], ...] = ()) -> Any:
    from builtin_interfaces.msg import Time

    from amslam_msgs.srv import PlanToObject

    return peer.call(PlanToObject, '/amslam/plan_to_object', PlanToObject.Request(
        target=target, container=container, start_row=start[0], start_col=start[1],
        start_rotation=start[2], map_stamp=Time(sec=map_sec),
        blocked_rows=[b[0] for b in blocked], blocked_cols=[b[1] for b in blocked],
        blocked_rotations=[b[2] for b in blocked]), timeout_s=10)


def test_large_object_plan_matches_the_core(planner) -> None:
    from amslam_mapping.neural_slam import SemanticMap
    from amslam_planning.online_planner import OnlinePlanner
    from amslam_planning.waypoints import WaypointGenerator

    peer, _, store, _ = planner
    reply = wait_for(lambda: (r := plan(peer, 'Fridge')).success and r, 10, 'a fridge plan')
    expected = OnlinePlanner(WaypointGenerator(SemanticMap.from_confidences(room_map()),
                                               store)).plan('Fridge', None, (18, 18, 0),
                                                            visited=[(18, 18)])
    wp = reply.waypoint
    assert (wp.row, wp.col, wp.rotation) == tuple(expected.waypoint.pose)
    assert list(reply.actions) == expected.actions and reply.actions
    assert wp.source == 'object_map' and wp.horizon == wp.HORIZON_UNKNOWN
    assert reply.error_code == '' and 'Fridge' in wp.reason
    assert expected.waypoint.backup_used == 3          # the fridge's 3 back-up steps


def test_small_object_from_its_sighting(planner) -> None:
    peer, _, _, _ = planner
    reply = plan(peer, 'Apple', 'CounterTop')
    assert reply.success, reply.message
    assert (reply.waypoint.row, reply.waypoint.col, reply.waypoint.rotation) == (16, 20, 90)
    assert reply.waypoint.source == 'instance_mask' and 'horizon 45' in reply.waypoint.reason
    via = plan(peer, 'Mug', 'Fridge')                  # never seen: its container's waypoint
    assert via.success and via.waypoint.source == 'container'


@pytest.mark.parametrize('target, container, start, code, words', [
    ('Floor', '', (18, 18, 0), 'UNKNOWN_CLASS', 'unknown object class'),
    ('', '', (18, 18, 0), 'BAD_REQUEST', 'empty target'),
    ('apple', '', (18, 18, 0), 'UNKNOWN_CLASS', 'CamelCase'),
    ('Apple', 'wall', (18, 18, 0), 'UNKNOWN_CLASS', 'wall'),
    ('Toaster', '', (18, 18, 0), 'NOT_OBSERVED', 'Toaster'),
    ('Sofa', 'None', (18, 18, 0), 'NOT_OBSERVED', 'Sofa'),
    ('Fridge', '', (40, 2, 0), 'BAD_REQUEST', 'off the'),
    ('Fridge', '', (18, 18, 45), 'BAD_REQUEST', 'multiple of 90'),
    ('Fridge', '', (2, 2, 0), 'START_BLOCKED', 'boxed in'),
])
def test_bad_requests_answer_false_and_it_keeps_serving(planner, target: str, container: str,
                                                        start: tuple[int, int, int], code: str,
                                                        words: str) -> None:
    peer, process, _, _ = planner
    reply = plan(peer, target, container, start)
    assert not reply.success and reply.error_code == code, (reply.error_code, reply.message)
    assert words in reply.message
    assert plan(peer, 'Fridge').success and process.poll() is None


def test_a_map_older_than_map_stamp_is_a_timeout(planner) -> None:
    peer, process, _, _ = planner
    start = time.monotonic()
    reply = plan(peer, 'Fridge', map_sec=6)             # the only map is of t = 5 s
    assert not reply.success and reply.error_code == 'MAP_TIMEOUT', reply.message
    assert time.monotonic() - start >= 1.5              # it waited (map_wait_s 2.0)
    assert plan(peer, 'Fridge', map_sec=4).success and process.poll() is None


def test_blocked_moves_are_avoided(planner) -> None:
    peer, _, _, _ = planner
    free = plan(peer, 'Fridge')
    assert free.success and free.actions[0] == 'MoveAhead'
    detour = plan(peer, 'Fridge', blocked=((18, 18, 0),))
    assert detour.success, detour.message
    assert len(detour.actions) > len(free.actions)
    assert (18, 18, 0) not in moves_from((18, 18, 0), detour.actions)


def moves_from(start: tuple[int, int, int], actions: list[str]) -> list[tuple[int, int, int]]:
    """The states from which each MoveAhead of ``actions`` was taken."""
    from amslam_common.map_frame import forward_vector

    (row, col, rot), out = start, []
    for action in actions:
        if action == 'MoveAhead':
            out.append((row, col, rot))
            dr, dc = forward_vector(rot)
            row, col = row + dr, col + dc
        else:
            rot = (rot + (90 if action == 'RotateRight' else -90)) % 360
    return out


def test_blocked_lists_of_different_lengths_are_a_bad_request(planner) -> None:
    from builtin_interfaces.msg import Time

    from amslam_msgs.srv import PlanToObject

    peer, _, _, _ = planner
    reply = peer.call(PlanToObject, '/amslam/plan_to_object', PlanToObject.Request(
        target='Fridge', start_row=18, start_col=18, start_rotation=0, map_stamp=Time(sec=5),
        blocked_rows=[18], blocked_cols=[], blocked_rotations=[0]), timeout_s=10)
    assert not reply.success and reply.error_code == 'BAD_REQUEST' and 'lengths' in reply.message


def test_a_garbage_map_is_reported_and_the_last_good_one_kept(planner) -> None:
    """The map arrives serialized and is decoded when a plan needs it: a malformed one is
    logged there, and the planner goes on with the last map that decoded."""
    from builtin_interfaces.msg import Time

    from amslam_mapping.map_messages import semantic_map_to_msg
    from amslam_msgs.msg import SemanticMap as SemanticMapMsg

    peer, process, _, log = planner
    bad = semantic_map_to_msg(room_map(), Time(sec=7))
    bad.class_names = ['Nothing'] * len(bad.class_names)
    peer.publisher(SemanticMapMsg, '/amslam/semantic_map', latched=True).publish(bad)
    reply = plan(peer, 'Fridge', map_sec=7)           # only the garbage one is that new
    assert not reply.success and reply.error_code == 'MAP_TIMEOUT', reply.message
    assert 'the latest map is 5000000000 ns' in reply.message
    wait_for(lambda: 'semantic map ignored' in log.read_text(), 10, 'the garbage reported')
    assert plan(peer, 'Fridge', map_sec=5).success and process.poll() is None
