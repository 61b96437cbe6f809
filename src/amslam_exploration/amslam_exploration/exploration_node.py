"""exploration_node: the exploration phase, in lock-step with the simulator and the map.

Service ``/amslam/exploration/run`` (Explore). With ``policy:=random`` (the paper's random
exploration, appendix Ablation I) it runs :class:`ExplorationDriver` (spin and zigzag
augmentation, stop conditions) one action at a time:

1. observe: the agent's map pose (from its latest state, the map frame starting at the episode's
   step-0 state), horizon, the explored area and the post-processed navigable map of that step;
2. decide: ``driver.next_action``; publish it on ``/amslam/exploration/cmd`` (``seq`` strictly
   increasing, ``injected`` for augmentation actions, ``policy``);
3. wait for the agent state that answers that ``seq`` and for ``/amslam/semantic_map`` and
   ``/amslam/explored_area`` of that state's stamp (or later), then report the outcome.

Nothing runs ahead of the simulator or the map, so the same seed gives the same episode. Stops
when the policy says Stop, after ``max_failures`` failed actions or ``max_steps`` actions
(injected ones included), or when the simulator ends the episode. ``policy:=none`` returns at
once with 0 steps. The response has the coverage (distinct cells visited, start included) and
the coverage efficiency (coverage / policy steps).

Parameters: ``policy`` (``random`` | ``none``), ``max_steps`` (500), ``max_failures`` (4),
``seed`` (0), ``step_timeout_s`` (10.0), ``timing_log_every`` (0: off; N: log the mean time per
step of each stage, waits included, every N steps).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from amslam_common.episode_start import EpisodeStart, NoEpisodeStartError
from amslam_common.map_frame import MapPose, WorldPose
from amslam_common.spin import spin_node
from amslam_common.stage_timer import StageTimer
from amslam_exploration.augmentation import STOP, ActionAugmenter
from amslam_exploration.budget import ExplorationBudget
from amslam_exploration.driver import ExplorationDriver
from amslam_exploration.policy import ExplorationObservation, ExplorationTask
from amslam_exploration.random_exploration import RandomExplorationPolicy
from amslam_mapping.map_messages import MapMessageError, explored_from_msg, semantic_map_from_msg
from amslam_mapping.stamp_grouping import stamp_key
from amslam_msgs.msg import AgentState, ExplorationCommand, ExploredArea, SemanticMap
from amslam_msgs.srv import Explore

STEP_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
SERVICE = '/amslam/exploration/run'
POLICIES = ('random', 'none')
STOP_REASONS = {'stop': 'stop', 'failures': 'failures', 'steps': 'budget'}


class ExplorationError(RuntimeError):
    """The phase could not go on (no simulator answer, no map); the message says why."""


def _key(header: Any) -> int:
    return stamp_key(header.stamp.sec, header.stamp.nanosec)


class ExplorationNode(Node):
    """Runs one exploration phase per service call."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('exploration_node', **node_kwargs)
        self.policy_name = str(self.declare_parameter('policy', 'random').value)
        self.max_steps = int(self.declare_parameter('max_steps', 500).value)
        self.max_failures = int(self.declare_parameter('max_failures', 4).value)
        self.seed = int(self.declare_parameter('seed', 0).value)
        self.timeout_s = float(self.declare_parameter('step_timeout_s', 10.0).value)
        self.timing_every = int(self.declare_parameter('timing_log_every', 0).value)
        self.timer = StageTimer('step')
        if self.policy_name not in POLICIES:
            raise ValueError(f"policy '{self.policy_name}' is not one of {', '.join(POLICIES)}")
        if self.max_steps < 1 or self.max_failures < 1:
            raise ValueError('max_steps and max_failures must be >= 1')
        self._cv = threading.Condition()
        self._episode = EpisodeStart()
        self._latest: AgentState | None = None
        self._by_seq: dict[int, AgentState] = {}
        self._map_msg: SemanticMap | None = None
        self._explored_msg: ExploredArea | None = None
        self._seq = 0
        topics = MutuallyExclusiveCallbackGroup()
        self.create_subscription(AgentState, '/amslam/agent_state', self._on_state, STEP_QOS,
                                 callback_group=topics)
        self.create_subscription(SemanticMap, '/amslam/semantic_map', self._on_map, LATCHED_QOS,
                                 callback_group=topics)
        self.create_subscription(ExploredArea, '/amslam/explored_area', self._on_explored,
                                 LATCHED_QOS, callback_group=topics)
        self.pub_cmd = self.create_publisher(ExplorationCommand, '/amslam/exploration/cmd',
                                             STEP_QOS)
        self.create_service(Explore, SERVICE, self._on_explore,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.get_logger().info(f'exploration_node ready: policy={self.policy_name}, max_steps='
                               f'{self.max_steps}, max_failures={self.max_failures}, seed='
                               f'{self.seed}')

    # -- topics ---------------------------------------------------------------------------------
    def _on_state(self, msg: AgentState) -> None:
        with self._cv:
            self._episode.update(int(msg.step_count),
                                 WorldPose(float(msg.x), float(msg.y), int(msg.rotation)))
            if self._latest is None or _key(msg.header) >= _key(self._latest.header):
                self._latest = msg
            seq = int(msg.command_seq)
            if seq > 0 and seq not in self._by_seq:  # /sim/step states repeat the last seq
                self._by_seq[seq] = msg
            self._cv.notify_all()

    def _on_map(self, msg: SemanticMap) -> None:
        with self._cv:
            self._map_msg = msg
            self._cv.notify_all()

    def _on_explored(self, msg: ExploredArea) -> None:
        with self._cv:
            self._explored_msg = msg
            self._cv.notify_all()

    def _wait(self, ready: Callable[[], Any], what: str) -> Any:
        """Block until ``ready()`` is truthy (under the lock); ExplorationError on timeout."""
        deadline = time.monotonic() + self.timeout_s
        with self._cv:
            while not (value := ready()):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise ExplorationError(f'no {what} within {self.timeout_s:.1f} s')
                self._cv.wait(remaining)
            return value

    # -- service --------------------------------------------------------------------------------
    def _on_explore(self, request: Explore.Request,
                    response: Explore.Response) -> Explore.Response:
        if self.policy_name == 'none':
            response.success, response.stop_reason = True, 'stop'
            response.message = 'policy none: no exploration'
            response.coverage = 1
            return response
        try:
            self._explore(request.task, response)
        except (ExplorationError, NoEpisodeStartError, MapMessageError) as err:
            response.success, response.stop_reason, response.message = False, 'error', str(err)
            self.get_logger().error(f'exploration failed: {err}')
        return response

    def _explore(self, task: Any, response: Explore.Response) -> None:
        state = self._wait(lambda: self._latest, 'agent state (is sim_node up and reset?)')
        if state.episode_done:
            raise ExplorationError('the episode is already over (episode_done)')
        with self._cv:
            self._seq = max(self._seq, int(state.command_seq))
            self._by_seq = {s: m for s, m in self._by_seq.items() if s > self._seq}
        policy = RandomExplorationPolicy(self.seed)
        driver = ExplorationDriver(policy, ActionAugmenter(),
                                   ExplorationBudget(self.max_steps, self.max_failures))
        pose = self._map_pose(state)
        driver.reset(ExplorationTask(goal=task.goal_text), pose)
        timer = self.timer
        while True:
            nav, explored = self._map_of(state)
            with timer('decide'):
                action = driver.next_action(ExplorationObservation(
                    pose, int(state.horizon), explored.egocentric(pose), nav,
                    last_action=state.last_action or None,
                    last_action_success=bool(state.last_action_success)))
            if action is None:
                break
            state = self._execute(action.action, action.injected)
            pose = self._map_pose(state)
            driver.report(bool(state.last_action_success), pose)
            timer.count()
            if self.timing_every > 0 and timer.units >= self.timing_every:
                self.get_logger().info(f'timing {timer.report()}')
            if state.episode_done:
                break
        if driver.stop_reason == 'stop':
            self._publish(STOP, False)
        coverage = driver.coverage
        response.success = True
        response.stop_reason = STOP_REASONS.get(driver.stop_reason or '', 'budget')
        response.steps, response.failures = driver.budget.steps, driver.budget.failures
        response.policy_steps = coverage.policy_steps
        response.coverage, response.coverage_efficiency = coverage.coverage, coverage.efficiency
        response.message = (f'{self.policy_name} exploration stopped ({response.stop_reason}'
                            f'{", episode over" if state.episode_done else ""}) after '
                            f'{response.steps} steps ({response.policy_steps} by the policy), '
                            f'coverage {coverage.coverage}')
        self.get_logger().info(response.message)

    def _map_pose(self, state: AgentState) -> MapPose:
        with self._cv:
            return self._episode.to_map(WorldPose(float(state.x), float(state.y),
                                                  int(state.rotation)))

    def _map_of(self, state: AgentState) -> tuple[np.ndarray, Any]:
        """The navigable map and explored area of the state's step (waits for them)."""
        key = _key(state.header)

        def ready() -> tuple[SemanticMap, ExploredArea] | None:
            m, e = self._map_msg, self._explored_msg
            if m is None or e is None or _key(m.header) < key or _key(e.header) < key:
                return None
            return m, e

        with self.timer('wait for the map'):
            map_msg, explored_msg = self._wait(ready, f'map of step {state.step_count} (is '
                                               'mapping_node running, and sim_node publishing '
                                               'ground truth for its oracle?)')
        with self.timer('decode map'):
            explored, _ = explored_from_msg(explored_msg)
            return semantic_map_from_msg(map_msg).navigable(), explored

    def _execute(self, action: str, injected: bool) -> AgentState:
        seq = self._publish(action, injected)
        with self.timer('wait for the simulator'):
            return self._wait(lambda: self._by_seq.pop(seq, None),
                              f'agent state answering command {seq} ({action})')

    def _publish(self, action: str, injected: bool) -> int:
        with self._cv:
            self._seq += 1
            seq = self._seq
        msg = ExplorationCommand(seq=seq, action=action, injected=injected,
                                 policy=self.policy_name)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_cmd.publish(msg)
        return seq


def main(args: list[str] | None = None) -> None:
    spin_node(ExplorationNode, args, threads=2)


if __name__ == '__main__':
    main()
