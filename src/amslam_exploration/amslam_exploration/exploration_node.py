"""exploration_node: the exploration phase, in lock-step with the simulator and the map.

Service ``/amslam/exploration/run`` (Explore). It runs the pure core
:class:`amslam_exploration.phase.ExplorationPhase` with the policy named by ``policy`` (an entry of
:data:`amslam_exploration.policy.POLICIES`: ``random`` is the paper's random exploration, appendix
Ablation I; ``multimodal`` the multimodal exploration transformer; ``semantic-search`` the search
by a location prior; ``none`` skips the phase) and :class:`ExplorationDriver` (spin and zigzag
augmentation, stop conditions); this node is the phase's world (:class:`TopicWorld`), one action
at a time. For a policy that reads language (``uses_subgoals``) the request's instructions are
read by the learned subgoal and target object parsers (in process,
:class:`amslam_exploration.subgoals.ParserReader`): the navigation ones, with their instruction
and the next, are the phase's subgoals. A policy that takes frames (``frame_horizon_deg``) gets
``/camera/image_raw`` of its step's pose at that horizon.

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

Parameters: :class:`ExplorationParameters`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import Image

from amslam_common.conversions import ImageFormatError, from_image_msg
from amslam_common.episode_start import EpisodeStart, NoEpisodeStartError
from amslam_common.lean_executor import defer
from amslam_common.map_frame import MapPose, WorldPose
from amslam_common.params import declare_parameters, param
from amslam_common.qos import LATCHED_QOS, STEP_QOS
from amslam_common.services import service_handler, topic_handler
from amslam_common.spin import spin_node
from amslam_common.stage_timer import StageTimer
from amslam_common.stamps import header_ns
from amslam_exploration.augmentation import STOP, ActionAugmenter
from amslam_exploration.budget import ExplorationBudget
from amslam_exploration.driver import ExplorationDriver
from amslam_exploration.phase import (
    AgentView,
    ExplorationPhase,
    ExplorationWorld,
    ExplorationWorldError,
    StepMaps,
)
from amslam_exploration.policy import POLICIES, ExplorationPolicy, ExplorationTask
from amslam_exploration.subgoals import ParserReader, navigation_subgoals
from amslam_mapping.map_messages import MapMessageError, explored_from_msg, semantic_map_from_msg
from amslam_msgs.msg import (
    AgentState,
    ExplorationCommand,
    ExploredArea,
    SemanticMap,
    SmallObjectObservations,
)
from amslam_msgs.srv import Explore

SERVICE = '/amslam/exploration/run'
IMAGES_KEPT = 4


@dataclass(frozen=True)
class ExplorationParameters:
    """exploration_node's parameters (``seed`` and the limits apply from the next phase on)."""

    policy: str = param('random', 'the exploration policy (registry POLICIES)',
                        choices=POLICIES.names)
    max_steps: int = param(500, 'actions per phase at most, injected ones included', low=1,
                           read_only=False)
    max_failures: int = param(4, 'failed actions that end the phase', low=1, read_only=False)
    seed: int = param(0, "the policy's random seed", read_only=False)
    step_timeout_s: float = param(10.0, 'seconds to wait for the simulator or the map per step',
                                  low=0.1, read_only=False)
    timing_log_every: int = param(0, 'log the mean time per step of each stage (waits included) '
                                  'after each phase (0: off)', low=0, read_only=False)
    max_subgoal_steps: int = param(40, 'policy steps per navigation subgoal before a learned or '
                                   'search policy ends it (multimodal, semantic-search)', low=1,
                                   read_only=False)
    multimodal_checkpoint: str = param('', "the multimodal policy's checkpoint (.pt with its "
                                       '.json sidecar; empty: the shipped one)')
    multimodal_language: str = param('full', "the multimodal policy's language: full (this and "
                                     "the next subgoal's instruction), partial (this one only), "
                                     'none', choices=('full', 'partial', 'none'))
    multimodal_explored_area: bool = param(True, 'the multimodal policy reads the explored area')
    location_prior: str = param('', "the semantic search's location prior (JSON; empty: the "
                                'shipped one)')
    parser_checkpoint_dir: str = param('', 'the learned parsers that read the instructions for '
                                       'a language policy (empty: the shipped ones)')


class TopicWorld(ExplorationWorld):
    """The exploration phase's world on the graph: agent states, maps and commands.

    Waits block on a condition variable that the node's subscriptions (another thread) notify.
    """

    def __init__(self, node: ExplorationNode) -> None:
        self.node = node
        self.cv = threading.Condition()
        self.episode = EpisodeStart()
        self.latest: AgentState | None = None
        self.by_seq: dict[int, AgentState] = {}
        self.map_msg: SemanticMap | None = None
        self.explored_msg: ExploredArea | None = None
        self.objects_msg: SmallObjectObservations | None = None
        self.images: dict[int, Image] = {}
        self.seq = 0

    # -- fed by the subscriptions ---------------------------------------------------------------
    def on_state(self, msg: AgentState) -> None:
        with self.cv:
            self.episode.update(int(msg.step_count), _world(msg))
            if self.latest is None or header_ns(msg) >= header_ns(self.latest):
                self.latest = msg
            seq = int(msg.command_seq)
            if seq > 0 and seq not in self.by_seq:  # /sim/step states repeat the last seq
                self.by_seq[seq] = msg
            self.cv.notify_all()

    def on_map(self, msg: SemanticMap) -> None:
        with self.cv:
            self.map_msg = msg
            self.cv.notify_all()

    def on_explored(self, msg: ExploredArea) -> None:
        with self.cv:
            self.explored_msg = msg
            self.cv.notify_all()

    def on_objects(self, msg: SmallObjectObservations) -> None:
        with self.cv:
            self.objects_msg = msg
            self.cv.notify_all()

    def on_image(self, msg: Image) -> None:
        with self.cv:
            self.images[header_ns(msg)] = msg
            while len(self.images) > IMAGES_KEPT:
                del self.images[min(self.images)]
            self.cv.notify_all()

    # -- the port -------------------------------------------------------------------------------
    def start(self) -> AgentView:
        state = self._wait(lambda: self.latest, 'agent state (is sim_node up and reset?)')
        with self.cv:
            self.seq = max(self.seq, int(state.command_seq))
            self.by_seq = {s: m for s, m in self.by_seq.items() if s > self.seq}
        return self._view(state)

    def maps(self, agent: AgentView) -> StepMaps:
        key = agent.stamp_ns

        def ready() -> tuple[SemanticMap, ExploredArea] | None:
            m, e = self.map_msg, self.explored_msg
            if m is None or e is None or header_ns(m) < key or header_ns(e) < key:
                return None
            return m, e

        map_msg, explored_msg = self._wait(ready, f'map of step {agent.step_count} (is '
                                           'mapping_node running, and sim_node publishing '
                                           'ground truth for its oracle?)')
        explored, _ = explored_from_msg(explored_msg)
        semantic = semantic_map_from_msg(map_msg)
        with self.cv:
            objects = self.objects_msg
        sightings = {o.object_type: (int(o.row), int(o.col), int(o.rotation), int(o.mask_area))
                     for o in (objects.observations if objects else ())}
        return StepMaps(semantic.navigable(), explored.egocentric(agent.pose),
                        semantic.confidences, sightings)

    def image(self, agent: AgentView) -> np.ndarray | None:
        key = agent.stamp_ns
        msg = self._wait(lambda: self.images.get(key), f'camera image of step {agent.step_count}')
        try:
            return from_image_msg(msg, 'rgb8')
        except ImageFormatError as err:
            raise ExplorationWorldError(f'bad camera image: {err}') from err

    def execute(self, action: str, injected: bool) -> AgentView:
        seq = self.publish(action, injected)
        state = self._wait(lambda: self.by_seq.pop(seq, None),
                           f'agent state answering command {seq} ({action})')
        return self._view(state)

    def announce_stop(self) -> None:
        self.publish(STOP, False)

    def publish(self, action: str, injected: bool) -> int:
        with self.cv:
            self.seq += 1
            seq = self.seq
        msg = ExplorationCommand(seq=seq, action=action, injected=injected,
                                 policy=self.node.params.policy)
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.node.pub_cmd.publish(msg)
        return seq

    def _view(self, state: AgentState) -> AgentView:
        with self.cv:
            pose: MapPose = self.episode.to_map(_world(state))
        return AgentView(pose, int(state.horizon), int(state.step_count),
                         bool(state.episode_done), state.last_action,
                         bool(state.last_action_success), header_ns(state))

    def _wait(self, ready: Callable[[], Any], what: str) -> Any:
        """Block until ``ready()`` is truthy (under the lock); ExplorationWorldError on timeout."""
        timeout = self.node.params.step_timeout_s
        deadline = time.monotonic() + timeout
        with self.cv:
            while not (value := ready()):
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise ExplorationWorldError(f'no {what} within {timeout:.1f} s')
                self.cv.wait(remaining)
            return value


def _world(msg: AgentState) -> WorldPose:
    return WorldPose(float(msg.x), float(msg.y), int(msg.rotation))


class ExplorationNode(Node):
    """Runs one exploration phase per service call."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('exploration_node', **node_kwargs)
        self.params = declare_parameters(self, ExplorationParameters, on_change=self._on_params)
        probe = POLICIES.create(self.params.policy, self.params)  # fails at start, not later
        self.timer = StageTimer('step')
        self.world = TopicWorld(self)
        topics = MutuallyExclusiveCallbackGroup()
        # read at every step during the exploration phase (the Explore service), in batches
        # outside it
        subscribe = [(AgentState, '/amslam/agent_state', self._on_state, STEP_QOS),
                     (SemanticMap, '/amslam/semantic_map', self._on_map, LATCHED_QOS),
                     (ExploredArea, '/amslam/explored_area', self._on_explored, LATCHED_QOS),
                     (SmallObjectObservations, '/amslam/small_objects', self._on_objects,
                      LATCHED_QOS)]
        if probe.frame_horizon_deg is not None:
            subscribe.append((Image, '/camera/image_raw', self._on_image, STEP_QOS))
        for msg_type, topic, callback, qos in subscribe:
            defer(self.create_subscription(msg_type, topic, callback, qos,
                                           callback_group=topics))
        self.reader = ParserReader(self.params.parser_checkpoint_dir)
        self.pub_cmd = self.create_publisher(ExplorationCommand, '/amslam/exploration/cmd',
                                             STEP_QOS)
        self.create_service(Explore, SERVICE, self._on_explore,
                            callback_group=MutuallyExclusiveCallbackGroup())
        p = self.params
        self.get_logger().info(f'exploration_node ready: policy={p.policy} '
                               f'({POLICIES.note(p.policy)}), max_steps={p.max_steps}, '
                               f'max_failures={p.max_failures}, seed={p.seed}')

    def _on_params(self, params: ExplorationParameters) -> None:
        self.params = params

    @topic_handler
    def _on_state(self, msg: AgentState) -> None:
        self.world.on_state(msg)

    @topic_handler
    def _on_map(self, msg: SemanticMap) -> None:
        self.world.on_map(msg)

    @topic_handler
    def _on_explored(self, msg: ExploredArea) -> None:
        self.world.on_explored(msg)

    @topic_handler
    def _on_objects(self, msg: SmallObjectObservations) -> None:
        self.world.on_objects(msg)

    @topic_handler
    def _on_image(self, msg: Image) -> None:
        self.world.on_image(msg)

    def task(self, request: Explore.Request, policy: ExplorationPolicy) -> ExplorationTask:
        """The phase's task: the goal, and for a language policy the parsed navigation
        subgoals."""
        goal = request.task.goal_text
        if not policy.uses_subgoals:
            return ExplorationTask(goal=goal)
        subgoals = navigation_subgoals(list(request.task.instructions), self.reader)
        self.get_logger().info(f'{len(subgoals)} navigation subgoals: '
                               + '; '.join(f'{sg.target or "?"} (in {sg.container or "-"})'
                                           for sg in subgoals))
        return ExplorationTask(goal=goal, subgoals=subgoals)

    @service_handler
    def _on_explore(self, request: Explore.Request,
                    response: Explore.Response) -> Explore.Response:
        p = self.params
        policy = POLICIES.create(p.policy, p)
        if not policy.explores:
            response.success, response.stop_reason = True, Explore.Response.STOP_POLICY
            response.message = f'policy {p.policy}: no exploration'
            response.coverage = 1
            return response
        driver = ExplorationDriver(policy, ActionAugmenter(),
                                   ExplorationBudget(p.max_steps, p.max_failures))
        phase = ExplorationPhase(driver, self.world, self.timer)
        try:
            result = phase.run(self.task(request, policy))
        except (ExplorationWorldError, NoEpisodeStartError, MapMessageError) as err:
            response.success, response.stop_reason = False, Explore.Response.STOP_ERROR
            response.message = str(err)
            self.get_logger().error(f'exploration failed: {err}')
            return response
        response.success, response.stop_reason = True, result.stop_reason
        response.steps, response.failures = result.steps, result.failures
        response.policy_steps = result.policy_steps
        response.coverage, response.coverage_efficiency = (result.coverage,
                                                           result.coverage_efficiency)
        response.message = (f'{p.policy} exploration stopped ({result.stop_reason}'
                            f'{", episode over" if result.episode_done else ""}) after '
                            f'{result.steps} steps ({result.policy_steps} by the policy), '
                            f'coverage {result.coverage}')
        self.get_logger().info(response.message)
        notes = getattr(policy, 'notes', None) or getattr(getattr(policy, 'search', None),
                                                          'notes', None)
        if notes:
            self.get_logger().info('policy notes: ' + '; '.join(notes))
        if p.timing_log_every > 0:
            self.get_logger().info(f'timing {self.timer.report()}')
        return response


def main(args: list[str] | None = None) -> None:
    spin_node(ExplorationNode, args, threads=2)


if __name__ == '__main__':
    main()
