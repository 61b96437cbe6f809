"""execution_node as a real process against fake simulator, mapping and planner services."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from tests.support.peer import Peer, alive_or_log, node_process, services_up, wait_for

pytestmark = pytest.mark.graph

MAP_DELAY_S = 0.02
APPLE_AREA = {45: 900, 30: 400, 60: 100}   # px of the apple per horizon


class FakeGraph:
    """/sim/step, /sim/gt/subgoals, /sim/gt/object_mask and /amslam/plan_to_object."""

    def __init__(self, peer: Peer) -> None:
        from builtin_interfaces.msg import Time

        from amslam_msgs.msg import AgentState, SemanticMap
        from amslam_msgs.srv import GetObjectMask, GetSubgoals, PlanToObject, Step

        self.Time, self.AgentState = Time, AgentState
        self.pub_state = peer.publisher(AgentState, '/amslam/agent_state')
        self.pub_map = peer.publisher(SemanticMap, '/amslam/semantic_map', latched=True)
        peer.service(Step, '/sim/step', self.on_step)
        peer.service(GetSubgoals, '/sim/gt/subgoals', self.on_subgoals)
        peer.service(GetObjectMask, '/sim/gt/object_mask', self.on_mask)
        peer.service(PlanToObject, '/amslam/plan_to_object', self.on_plan)
        self.lock = threading.Lock()
        self.sec = 2000
        self.refuse_subgoals = False
        self.reset()

    def reset(self) -> None:
        with self.lock:
            self.x, self.y, self.rot, self.horizon = 1.0, 1.0, 0, 30
            self.steps = self.failures = 0
            self.held = ''
            self.requests: list[tuple[str, int, int]] = []   # action, mask px, horizon
            self.plans: list[tuple[Any, float]] = []
            self.map_times: dict[int, float] = {}
            self.last_sec = self.publish('Reset', True)

    def publish(self, action: str, ok: bool) -> int:
        from amslam_mapping.map_messages import semantic_map_to_msg

        self.sec += 1
        sec = self.sec
        state = self.AgentState(x=self.x, y=self.y, rotation=self.rot, horizon=self.horizon,
                                step_count=self.steps, failure_count=self.failures,
                                held_object_type=self.held, held_object_id=(
                                    'Apple|1' if self.held else ''), last_action=action,
                                last_action_success=ok)
        state.header.stamp = self.Time(sec=sec)
        self.pub_state.publish(state)
        self.state = state
        msg = semantic_map_to_msg(np.zeros((21, 37, 37), np.float32), self.Time(sec=sec))

        def later() -> None:
            self.map_times[sec] = time.monotonic()
            self.pub_map.publish(msg)

        threading.Timer(MAP_DELAY_S, later).start()
        return sec

    def on_step(self, request: Any, response: Any) -> Any:
        with self.lock:
            mask = np.frombuffer(bytes(request.mask.data), np.uint8)
            self.requests.append((request.action, int((mask != 0).sum()), self.horizon))
            ok = True
            if request.action in ('LookUp', 'LookDown'):
                self.horizon += 15 if request.action == 'LookDown' else -15
            elif request.action == 'RotateRight':
                self.rot = (self.rot + 90) % 360
            elif request.action == 'MoveAhead':
                self.x += 0.25 if self.rot == 90 else 0.0
            elif request.action == 'PickupObject':
                ok = mask.size == 300 * 300 and self.horizon == 45
                self.held = 'Apple' if ok else ''
            self.steps += 1
            self.failures += not ok
            self.last_sec = self.publish(request.action, ok)
            response.success, response.message, response.state = ok, 'fake', self.state
            return response

    def on_subgoals(self, request: Any, response: Any) -> Any:
        from amslam_msgs.msg import Subgoal

        response.success = not self.refuse_subgoals
        response.message = 'no episode: call /sim/reset first' if self.refuse_subgoals else ''
        if response.success:
            response.subgoals = [
                Subgoal(index=0, type='GotoLocation', target='Apple', container='CounterTop'),
                Subgoal(index=1, type='PickupObject', target='Apple')]
        return response

    def on_mask(self, request: Any, response: Any) -> Any:
        from amslam_common.conversions import to_image_msg

        area = APPLE_AREA.get(self.horizon, 0) if request.object_type == 'Apple' else 0
        if not area:
            response.success, response.message = False, f'no {request.object_type} visible'
            return response
        mask = np.zeros((300, 300), np.uint8)
        mask.flat[:area] = 255
        response.success, response.object_id, response.area = True, 'Apple|1', area
        response.mask = to_image_msg(mask, 'mono8')
        return response

    def on_plan(self, request: Any, response: Any) -> Any:
        self.plans.append((request, time.monotonic(), self.last_sec))
        response.success = True
        response.waypoint.row, response.waypoint.col, response.waypoint.rotation = 18, 19, 90
        response.waypoint.horizon = response.waypoint.HORIZON_UNKNOWN
        response.waypoint.source, response.waypoint.reason = 'instance_mask', 'fake sighting'
        response.actions = ['RotateRight', 'MoveAhead']
        return response


@pytest.fixture(scope='module')
def graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Peer, FakeGraph, Any]]:
    logs = tmp_path_factory.mktemp('execution_node')
    with node_process(logs, 'amslam_interaction', 'execution_node',
                      {'service_timeout_s': 5.0}) as process:
        peer = Peer('execution_test')
        try:
            fake = FakeGraph(peer)
            wait_for(lambda: services_up(peer, ['/amslam/execution/run'])
                     or alive_or_log(process, logs, 'execution_node'), 40, 'execute service')
            assert not alive_or_log(process, logs, 'execution_node')
            wait_for(lambda: fake.pub_state.get_subscription_count() > 0, 10, 'subscription')
            yield peer, fake, process
        finally:
            peer.close()


def execute(peer: Peer, service: str = '/amslam/execution/run', instructions=()) -> Any:
    from amslam_msgs.msg import Task
    from amslam_msgs.srv import Execute

    return peer.call(Execute, service, Execute.Request(
        task=Task(goal_text='pick up the apple', instructions=list(instructions))),
        timeout_s=60)


def test_navigate_search_and_pick_up(graph) -> None:
    peer, fake, _ = graph
    fake.reset()
    peer.delivered(fake.pub_state, fake.pub_map)
    reply = execute(peer)
    assert reply.success, reply.message
    assert (reply.stop_reason, reply.subgoals_total, reply.subgoals_completed) == ('done', 2, 2)
    actions = [a for a, _, _ in fake.requests]
    assert actions == (['RotateRight', 'MoveAhead', 'LookDown', 'LookDown'] + ['LookUp'] * 5
                       + ['LookDown'] * 4 + ['PickupObject'])
    pickup = fake.requests[-1]
    assert pickup[1] == APPLE_AREA[45] and pickup[2] == 45     # the oracle mask, at h* = 45
    (request, _called, sec), = fake.plans
    assert (request.target, request.container) == ('Apple', 'CounterTop')
    assert (request.start_row, request.start_col, request.start_rotation) == (18, 18, 0)
    assert request.map_stamp.sec == sec                  # on the map of the latest step
    assert list(request.blocked_rows) == []
    wp, = reply.waypoints
    assert (wp.row, wp.col, wp.rotation, wp.horizon, wp.source) == (18, 19, 90, 45,
                                                                    'instance_mask')
    assert len(reply.log) == 2 and 'h* 45' in reply.log[0]
    assert 'oracle policy: PickupObject Apple' in reply.log[1]


def test_refused_subgoals_answer_false_and_it_keeps_serving(graph) -> None:
    peer, fake, process = graph
    fake.reset()
    peer.delivered(fake.pub_state, fake.pub_map)
    fake.refuse_subgoals = True
    try:
        reply = execute(peer)
    finally:
        fake.refuse_subgoals = False
    assert not reply.success and reply.stop_reason == 'error'
    assert 'no episode' in reply.message and not fake.requests
    fake.reset()
    peer.delivered(fake.pub_state, fake.pub_map)
    assert execute(peer).success and process.poll() is None


def test_parser_source_without_the_parser_is_a_clear_error(tmp_path) -> None:
    service = '/test/execution_parser/run'
    with node_process(tmp_path, 'amslam_interaction', 'execution_node',
                      {'subgoal_source': 'parser'}, name='execution_parser',
                      remap={'/amslam/execution/run': service}) as process:
        peer = Peer('execution_parser_test')
        try:
            from amslam_msgs.msg import AgentState

            pub = peer.publisher(AgentState, '/amslam/agent_state')
            wait_for(lambda: services_up(peer, [service])
                     or alive_or_log(process, tmp_path, 'execution_parser'), 40, 'service')
            wait_for(lambda: pub.get_subscription_count() > 0, 10, 'subscription')
            # repeated until the run sees one (the first may go before the reader matched)
            peer.node.create_timer(0.2, lambda: pub.publish(AgentState(x=1.0, y=1.0,
                                                                       step_count=0)))
            reply = execute(peer, service, ['Walk to the fridge.'])
            assert not reply.success and reply.stop_reason == 'error'
            assert '/amslam/parse_instruction' in reply.message
            assert 'not available' in reply.message
        finally:
            peer.close()
