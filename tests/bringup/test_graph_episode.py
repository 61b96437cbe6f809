"""A short episode through the real graph: sim_node + mapping, planner, exploration, execution.

Also measures the time per agent step through the nodes (printed; see the report).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from typing import Any

import pytest

from tests.support.peer import (
    Peer,
    alive_or_log,
    fast_repair_profile,
    node_process,
    services_up,
    wait_for,
)

pytestmark = pytest.mark.graph

EXPLORE_STEPS = 45
SPLIT, INDEX, SEED = 'valid_unseen', 0, 0
EXPERT_SERVICE = '/test/execution_expert/run'
NODES = [
    ('sim_node', 'amslam_sim', 'sim_node', {'publish_ground_truth': True}, None),
    ('mapping_node', 'amslam_mapping', 'mapping_node', {}, None),
    ('planner_node', 'amslam_planning', 'planner_node', {}, None),
    ('exploration_node', 'amslam_exploration', 'exploration_node',
     {'policy': 'random', 'max_steps': EXPLORE_STEPS, 'seed': SEED}, None),
    ('execution_node', 'amslam_interaction', 'execution_node', {'seed': SEED}, None),
    ('execution_expert', 'amslam_interaction', 'execution_node',
     {'navigation': 'expert', 'seed': SEED}, {'/amslam/execution/run': EXPERT_SERVICE}),
]
SERVICES = ['/sim/reset', '/sim/step', '/amslam/mapping/reset', '/amslam/plan_to_object',
            '/amslam/exploration/run', '/amslam/execution/run', EXPERT_SERVICE]


@pytest.fixture(scope='module')
def graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Peer, dict[str, Any]]]:
    logs = tmp_path_factory.mktemp('graph')
    with contextlib.ExitStack() as stack:
        stack.enter_context(fast_repair_profile(logs))
        procs = {name: stack.enter_context(node_process(logs, pkg, exe, params, name, remap))
                 for name, pkg, exe, params, remap in NODES}
        peer = Peer('graph_test')
        stack.callback(peer.close)

        def dead() -> str:
            return ''.join(alive_or_log(p, logs, n) for n, p in procs.items())

        wait_for(lambda: services_up(peer, SERVICES) or dead(), 90, 'the graph')
        assert not dead(), dead()
        yield peer, procs


def reset(peer: Peer) -> Any:
    from std_srvs.srv import Trigger

    from amslam_msgs.srv import Reset

    assert peer.call(Trigger, '/amslam/mapping/reset', Trigger.Request()).success
    reply = peer.call(Reset, '/sim/reset', Reset.Request(split=SPLIT, index=INDEX, seed=SEED))
    assert reply.success, reply.message
    return reply.task


def test_episode_explore_execute_evaluate(graph) -> None:
    from amslam_msgs.msg import ExplorationCommand, SemanticMap
    from amslam_msgs.srv import Evaluate, Execute, Explore

    peer, procs = graph
    maps = peer.recorder(SemanticMap, '/amslam/semantic_map', latched=True)
    commands = peer.recorder(ExplorationCommand, '/amslam/exploration/cmd')
    runs = []
    for _ in range(2):  # the same seed twice: the same exploration, command for command
        task = reset(peer)
        del commands[:]
        t0 = time.monotonic()
        explored = peer.call(Explore, '/amslam/exploration/run', Explore.Request(task=task),
                             120)
        t_explore = time.monotonic() - t0
        assert explored.success, explored.message
        n = explored.steps
        wait_for(lambda n=n: len(commands) >= n, 10, 'the commands')
        runs.append(([(c.action, c.injected) for c in commands], explored.coverage))
    assert runs[0] == runs[1]
    assert explored.steps == EXPLORE_STEPS and explored.stop_reason == 'budget'
    assert explored.coverage >= 2
    t0 = time.monotonic()
    executed = peer.call(Execute, '/amslam/execution/run', Execute.Request(task=task), 120)
    t_execute = time.monotonic() - t0
    assert executed.success, executed.message
    assert executed.stop_reason in ('done', 'failures', 'steps'), executed.message
    assert len(executed.log) >= 1 and executed.subgoals_total == len(task.instructions)
    judged = peer.call(Evaluate, '/sim/evaluate', Evaluate.Request())
    assert judged.success and judged.steps >= explored.steps
    wait_for(lambda: maps and maps[-1].header.stamp.sec > 0, 10, 'a map')
    exec_steps = judged.steps - explored.steps
    print(f'\n[graph] {task.task_type}: "{task.goal_text}"')
    print(f'[graph] exploration: {explored.steps} steps in {t_explore:.2f} s = '
          f'{1000 * t_explore / explored.steps:.1f} ms/step, coverage {explored.coverage}')
    print(f'[graph] execution: {exec_steps} steps in {t_execute:.2f} s'
          + (f' = {1000 * t_execute / exec_steps:.1f} ms/step' if exec_steps else ''))
    print(f'[graph] goal conditions {judged.goal_conditions_met}/{judged.goal_conditions_total}'
          f', success {judged.task_success}')
    for line in executed.log:
        print('[graph]  ', line)
    for name, process in procs.items():
        assert process.poll() is None, name


def test_expert_navigation_episode(graph) -> None:
    from amslam_msgs.srv import Evaluate, Execute

    peer, procs = graph
    assert all(p.poll() is None for p in procs.values())
    task = reset(peer)
    executed = peer.call(Execute, EXPERT_SERVICE, Execute.Request(task=task), 120)
    assert executed.success, executed.message
    navigations = [w for w in executed.waypoints if w.source == 'expert']
    assert navigations and 'ORACLE expert navigation' in executed.log[0]
    judged = peer.call(Evaluate, '/sim/evaluate', Evaluate.Request())
    print(f'\n[graph] expert navigation: {judged.steps} steps, goal conditions '
          f'{judged.goal_conditions_met}/{judged.goal_conditions_total}, success '
          f'{judged.task_success}')
    for line in executed.log:
        print('[graph]  ', line)
    # the expert (ORACLE) always arrives; whether the interactions then work depends on the task
    n_nav = sum(1 for line in executed.log if 'GotoLocation' in line)
    assert len(navigations) == n_nav and executed.subgoals_completed >= n_nav
    assert all('done' in line for line in executed.log if 'GotoLocation' in line)
