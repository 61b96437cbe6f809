"""The learned-perception variant receives no ground truth: its whole graph, a short episode,
then the graph itself is asked who publishes, subscribes to and calls what.

The variant's nodes run with its parameters (with ``--subgoals parser``: no oracle subgoals), the
episode's phases cut short (exploration and execution step limits) so the test stays quick; the
assertions are about the wiring, which a longer episode would not change:

- sim_node publishes no ``/sim/gt/*`` topic and no node subscribes to one;
- no node has a client of a ``/sim/gt/*`` service (the ORACLE subgoals, masks, expert routes);
- the learned parts are the ones that ran (mapping_node's predictor and detector are learned,
  execution_node's masks are learned) and the episode went through both phases.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import pytest

from amslam_bringup.graph import amslam_graph
from amslam_bringup.variants import variant
from tests.support.peer import (
    Peer,
    alive_or_log,
    fast_repair_profile,
    node_process,
    services_up,
    wait_for,
)

pytestmark = pytest.mark.graph

SPLIT, INDEX, SEED = 'valid_unseen', 0, 0
SHORT = {'exploration_node': {'max_steps': 12}, 'execution_node': {'max_steps': 12}}
GT_PREFIX = '/sim/gt/'


def _specs() -> list[Any]:
    chosen = variant('learned-perception', 'parser', SEED)
    overrides = {node: {**params, **SHORT.get(node, {})}
                 for node, params in chosen.overrides.items()}
    return amslam_graph(overrides, with_parser=True, preload_alfred=False)


@pytest.fixture(scope='module')
def graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Peer, dict[str, Any], Any]]:
    logs = tmp_path_factory.mktemp('learned_perception')
    specs = _specs()
    with contextlib.ExitStack() as stack:
        stack.enter_context(fast_repair_profile(logs))
        procs = {s.name: stack.enter_context(node_process(logs, s.package, s.executable,
                                                          dict(s.parameters), s.name))
                 for s in specs}
        peer = Peer('learned_perception_test')
        stack.callback(peer.close)

        def dead() -> str:
            return ''.join(alive_or_log(p, logs, n) for n, p in procs.items())

        ready = [svc for s in specs for svc in s.ready_services]
        wait_for(lambda: services_up(peer, ready) or dead(), 120, 'the graph')
        assert not dead(), dead()
        yield peer, procs, logs


def test_an_episode_without_ground_truth(graph) -> None:
    from std_srvs.srv import Trigger

    from amslam_msgs.srv import Evaluate, Execute, Explore, Reset

    peer, procs, logs = graph
    assert peer.call(Trigger, '/amslam/mapping/reset', Trigger.Request()).success
    reply = peer.call(Reset, '/sim/reset', Reset.Request(split=SPLIT, index=INDEX, seed=SEED))
    assert reply.success, reply.message
    explored = peer.call(Explore, '/amslam/exploration/run', Explore.Request(task=reply.task),
                         180)
    assert explored.success, explored.message
    assert explored.steps >= 1
    executed = peer.call(Execute, '/amslam/execution/run', Execute.Request(task=reply.task), 180)
    assert executed.success, executed.message
    judged = peer.call(Evaluate, '/sim/evaluate', Evaluate.Request())
    assert judged.success and judged.steps >= explored.steps

    topics = {name for name, _ in peer.node.get_topic_names_and_types()}
    gt_topics = sorted(t for t in topics if t.startswith(GT_PREFIX))
    for topic in gt_topics:  # a name may linger in the graph; nobody may use it
        assert peer.node.count_publishers(topic) == 0, topic
        assert peer.node.count_subscribers(topic) == 0, topic
    for name, namespace in peer.node.get_node_names_and_namespaces():
        if name.startswith('learned_perception_test'):
            continue
        clients = peer.node.get_client_names_and_types_by_node(name, namespace)
        oracle = [c for c, _ in clients if c.startswith(GT_PREFIX)]
        assert not oracle, f'{name} has clients of {oracle}'

    mapping_log = (logs / 'mapping_node.log').read_text()
    assert 'neural' in mapping_log and 'learned' in mapping_log, mapping_log[-2000:]
    execution_log = (logs / 'execution_node.log').read_text()
    assert 'mask_source=learned' in execution_log, execution_log[-2000:]
    for name, process in procs.items():
        assert process.poll() is None, name
