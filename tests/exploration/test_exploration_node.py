"""exploration_node as a real process against a fake simulator + mapping in the test."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from tests.support.peer import Peer, alive_or_log, node_process, services_up, wait_for

pytestmark = pytest.mark.graph

ROOM = 9            # world cells 0..8 x 0..8, start in the middle facing north
MAP_DELAY_S = 0.01  # the fake map comes this long after the state (lock-step must wait for it)


class FakeWorld:
    """Executes /amslam/exploration/cmd on a grid room; publishes the state, then the map."""

    def __init__(self, peer: Peer) -> None:
        from builtin_interfaces.msg import Time

        from amslam_msgs.msg import AgentState, ExplorationCommand, ExploredArea, SemanticMap

        self.Time, self.AgentState = Time, AgentState
        self.pub_state = peer.publisher(AgentState, '/amslam/agent_state')
        self.pub_map = peer.publisher(SemanticMap, '/amslam/semantic_map', latched=True)
        self.pub_explored = peer.publisher(ExploredArea, '/amslam/explored_area', latched=True)
        peer.subscribe(ExplorationCommand, '/amslam/exploration/cmd', self.on_cmd)
        self.lock = threading.Lock()
        self.sec = 1000
        self.silent = False
        self.hidden: set[tuple[int, int]] = set()
        self.commands: list[Any] = []
        self.cmd_times: list[float] = []
        self.map_times: dict[int, float] = {}

    def reset(self, hidden: set[tuple[int, int]] = frozenset()) -> None:
        self.cell, self.rot, self.horizon = (4, 4), 0, 30
        self.steps = self.failures = 0
        self.hidden = set(hidden)
        self.commands.clear()
        self.cmd_times.clear()
        self.map_times.clear()
        self.publish('Reset', True, 0)

    def on_cmd(self, msg: Any) -> None:
        with self.lock:
            self.commands.append(msg)
            self.cmd_times.append(time.monotonic())
            if self.silent or msg.action == 'Stop':
                return
            self.publish(msg.action, self.apply(msg.action), int(msg.seq))

    def apply(self, action: str) -> bool:
        if action == 'MoveAhead':
            d = {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}[self.rot]
            nxt = (self.cell[0] + d[0], self.cell[1] + d[1])
            ok = all(0 <= v < ROOM for v in nxt) and nxt not in self.hidden
            self.cell = nxt if ok else self.cell
        elif action in ('RotateLeft', 'RotateRight'):
            ok, self.rot = True, (self.rot + (90 if action == 'RotateRight' else -90)) % 360
        else:
            h = self.horizon + (15 if action == 'LookDown' else -15)
            ok = -30 <= h <= 60
            self.horizon = h if ok else self.horizon
        self.steps += 1
        self.failures += not ok
        return ok

    def publish(self, action: str, ok: bool, seq: int) -> None:
        from amslam_mapping.explored_area import ExploredArea
        from amslam_mapping.map_messages import explored_to_msg, semantic_map_to_msg

        self.sec += 1
        stamp = self.Time(sec=self.sec)
        state = self.AgentState(x=self.cell[0] * 0.25, y=self.cell[1] * 0.25, rotation=self.rot,
                                horizon=self.horizon, step_count=self.steps,
                                failure_count=self.failures, last_action=action,
                                last_action_success=ok, command_seq=seq)
        state.header.stamp = stamp
        self.pub_state.publish(state)
        conf = np.zeros((21, 37, 37), dtype=np.float32)
        conf[20, 18 - 4:18 + 5, 18 - 4:18 + 5] = 1.0     # the room, map frame (start at 18, 18)
        area = ExploredArea()
        area.update((18 - (self.cell[1] - 4), 18 + (self.cell[0] - 4), self.rot))
        maps = (semantic_map_to_msg(conf, stamp), explored_to_msg(area, stamp))

        def later() -> None:
            self.map_times[seq] = time.monotonic()
            self.pub_map.publish(maps[0])
            self.pub_explored.publish(maps[1])

        threading.Timer(MAP_DELAY_S, later).start()


@pytest.fixture(scope='module')
def world(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Peer, FakeWorld, Any]]:
    logs = tmp_path_factory.mktemp('exploration_node')
    # the node's default wait for each map: a map late on a loaded host is no failure
    params = {'max_steps': 80, 'seed': 3, 'step_timeout_s': 10.0}
    with node_process(logs, 'amslam_exploration', 'exploration_node', params) as process:
        peer = Peer('exploration_test')
        try:
            fake = FakeWorld(peer)
            wait_for(lambda: services_up(peer, ['/amslam/exploration/run'])
                     or alive_or_log(process, logs, 'exploration_node'), 40, 'explore service')
            assert not alive_or_log(process, logs, 'exploration_node')
            wait_for(lambda: fake.pub_state.get_subscription_count() > 0, 10, 'subscription')
            yield peer, fake, process
        finally:
            peer.close()


def explore(peer: Peer, service: str = '/amslam/exploration/run') -> Any:
    from amslam_msgs.msg import Task
    from amslam_msgs.srv import Explore

    return peer.call(Explore, service,
                     Explore.Request(task=Task(goal_text='look around')), timeout_s=60)


def test_random_exploration_in_lock_step_and_deterministic(world) -> None:
    peer, fake, _ = world
    runs = []
    for _ in range(2):
        fake.reset()
        peer.delivered(fake.pub_state, fake.pub_map)
        reply = explore(peer)
        assert reply.success, reply.message
        runs.append(([(c.action, c.injected) for c in fake.commands], reply.coverage))
    assert runs[0] == runs[1]                         # same seed, same episode
    assert reply.stop_reason == 'budget' and reply.steps == 80 and reply.failures == 0
    seqs = [c.seq for c in fake.commands]
    assert seqs == sorted(set(seqs)) and len(seqs) == 80
    assert [(c.action, c.injected) for c in fake.commands[:4]] == [
        ('LookDown', True), ('LookUp', True), ('LookUp', True), ('RotateRight', False)]
    assert all(c.policy == 'random' for c in fake.commands)
    assert reply.policy_steps == sum(not c.injected for c in fake.commands)
    # never a decision before the map of the previous step was out
    for k in range(1, len(fake.commands)):
        assert fake.cmd_times[k] > fake.map_times[seqs[k - 1]]
    assert reply.coverage >= 2
    assert reply.coverage_efficiency == pytest.approx(reply.coverage / reply.policy_steps)


def test_no_answer_is_an_error(world) -> None:
    peer, fake, process = world
    fake.reset()
    peer.delivered(fake.pub_state, fake.pub_map)
    fake.silent = True
    try:
        reply = explore(peer)
    finally:
        fake.silent = False
    assert not reply.success and reply.stop_reason == 'error'
    assert 'no agent state answering command' in reply.message
    assert process.poll() is None


def test_stops_at_four_failures_and_still_serves_after_an_error(world) -> None:
    peer, fake, _ = world
    fake.reset(hidden={(i, j) for i in range(ROOM) for j in range(ROOM)} - {(4, 4)})
    peer.delivered(fake.pub_state, fake.pub_map)
    reply = explore(peer)
    assert reply.success and reply.stop_reason == 'failures' and reply.failures == 4
    assert sum(c.action == 'MoveAhead' for c in fake.commands) == 4


def test_policy_none_returns_at_once(tmp_path) -> None:
    service = '/test/exploration_none/run'
    with node_process(tmp_path, 'amslam_exploration', 'exploration_node', {'policy': 'none'},
                      name='exploration_none', remap={'/amslam/exploration/run': service}
                      ) as process:
        peer = Peer('exploration_none_test')
        try:
            wait_for(lambda: services_up(peer, [service])
                     or alive_or_log(process, tmp_path, 'exploration_none'), 40, 'service')
            reply = explore(peer, service)
            assert reply.success and reply.steps == 0 and reply.stop_reason == 'stop'
            assert reply.coverage == 1 and reply.coverage_efficiency == 0.0
        finally:
            peer.close()
