"""execution_node: the execution phase (docs/graph.md) on the ROS graph.

Service ``/amslam/execution/run`` (Execute) runs :class:`amslam_interaction.execution.
ExecutionPhase` over the current episode: subgoals from ``/sim/gt/subgoals`` (ORACLE) or from
``/amslam/parse_instruction`` on the task's instructions; navigation through
``/amslam/plan_to_object`` (on the map of the latest step: the request's ``map_stamp``; the
MoveAhead transitions found blocked this phase in ``blocked_*``) and the horizon search, or
through ``/sim/gt/expert_navigation`` (ORACLE); interactions from the interaction policy
(``oracle``: ALFRED's expert decomposition, with the subgoals' planned instances) with masks
from ``/sim/gt/object_mask`` (ORACLE); every action through ``/sim/step``. The response has one
log line per subgoal and the waypoints used (their horizon as decided on arrival).

Per agent step: one ``/sim/step`` call; per plan, one ``/amslam/plan_to_object`` call (the
planner waits for the map of ``map_stamp``); during the horizon search and before each
interaction, one ``/sim/gt/object_mask`` call per object type (the planned instance preferred).

Publishes the subgoal it works on, latched, on ``/amslam/execution/subgoal`` (the
orchestrator's progress line, viewers).

Parameters: :class:`ExecutionParameters`. ``subgoal_source``, ``interaction_policy`` and
``mask_source`` name entries of the registries in :mod:`amslam_interaction.parts`; the node
creates service clients only for what the chosen parts (and ``navigation``) call, so a learned
configuration has no client of an ORACLE service.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import Image

from amslam_common.calls import ServiceTimeoutError, call, wait_for_service
from amslam_common.conversions import ImageFormatError, from_image_msg, to_image_msg
from amslam_common.episode_start import EpisodeStart, NoEpisodeStartError
from amslam_common.lean_executor import defer
from amslam_common.map_frame import MapPose, WorldPose
from amslam_common.params import declare_parameters, param
from amslam_common.qos import LATCHED_QOS, STEP_QOS
from amslam_common.services import service_handler, topic_handler
from amslam_common.spin import spin_node
from amslam_common.stamps import header_ns
from amslam_interaction.execution import (
    ERROR,
    HORIZON_STRATEGIES,
    NAVIGATIONS,
    ExecutionConfig,
    ExecutionPhase,
    ExpertOutcome,
    PlanOutcome,
    Robot,
    RobotError,
    RobotState,
    StepOutcome,
    WaypointInfo,
)
from amslam_interaction.interaction_policy import MaskReply
from amslam_interaction.parts import (
    GT_EXPERT_NAVIGATION,
    GT_OBJECT_MASK,
    GT_SUBGOALS,
    INTERACTION_POLICIES,
    MASK_SOURCES,
    PARSE_INSTRUCTION,
    PARSE_TASK,
    SUBGOAL_SOURCES,
    needs_camera,
    services_of,
)
from amslam_interaction.subgoal_source import SubgoalSourceError
from amslam_msgs.msg import AgentState
from amslam_msgs.msg import Subgoal as SubgoalMsg
from amslam_msgs.msg import Waypoint as WaypointMsg
from amslam_msgs.srv import (
    Execute,
    ExpertNavigation,
    GetObjectMask,
    GetSubgoals,
    ParseInstruction,
    ParseTask,
    PlanToObject,
    Step,
)

SERVICE = '/amslam/execution/run'
SUBGOAL_TOPIC = '/amslam/execution/subgoal'
DISCOVERY_S = 2.0
SIM_STEP = '/sim/step'
PLAN_TO_OBJECT = '/amslam/plan_to_object'
SERVICE_TYPES: dict[str, Any] = {
    SIM_STEP: Step, GT_SUBGOALS: GetSubgoals, GT_OBJECT_MASK: GetObjectMask,
    GT_EXPERT_NAVIGATION: ExpertNavigation, PLAN_TO_OBJECT: PlanToObject,
    PARSE_INSTRUCTION: ParseInstruction, PARSE_TASK: ParseTask,
}


@dataclass(frozen=True)
class ExecutionParameters:
    """execution_node's parameters (the variant switches of the execution phase)."""

    navigation: str = param('planner', 'planner: waypoints + Dijkstra + horizon search; expert: '
                            'ORACLE expert navigation (/sim/gt/expert_navigation)',
                            choices=NAVIGATIONS)
    expert_displacement_cells: int = param(0, 'expert navigation: move the goal pose by +-this '
                                           'many cells (Table 1)', low=0)
    expert_random_horizon: bool = param(False, 'expert navigation: end at a random horizon '
                                        '(Table 1)')
    horizon_strategy: str = param('search', 'search: the horizon search and backtracking; '
                                  'random: a random horizon (Table 4)',
                                  choices=HORIZON_STRATEGIES)
    subgoal_source: str = param('oracle', 'where the subgoals come from (registry '
                                'SUBGOAL_SOURCES)', choices=SUBGOAL_SOURCES.names)
    interaction_policy: str = param('oracle', 'how interaction subgoals become actions '
                                    '(registry INTERACTION_POLICIES)',
                                    choices=INTERACTION_POLICIES.names)
    mask_source: str = param('oracle', 'where interaction masks come from (registry '
                             'MASK_SOURCES)', choices=MASK_SOURCES.names)
    mask_checkpoint: str = param('', "the learned mask source's segmenter checkpoint ('': the "
                                 'shipped one)')
    mask_min_confidence: float = param(
        0.3, 'learned mask source: the least confidence (calibrated: the probability that the '
        'mask is right) of a mask an interaction is tried with', low=0.0, high=1.0)
    mask_zoom: float = param(
        1.0, 'learned mask source: also segment the central 1/zoom of the frame at the '
        "segmenter's full input size (small objects seen larger; 1: the whole frame only)",
        low=1.0)
    mask_query: float = param(
        0.05, "learned mask source: when no instance of the type reaches mask_min_confidence, "
        "ask the segmenter's softmax for the type and take its most probable component among "
        'the pixels of at least this probability (0: off)', low=0.0, high=0.99)
    image_wait_s: float = param(2.0, 'learned mask source: seconds to wait for the camera image '
                                'of the current step', low=0.0)
    interaction_checkpoint: str = param('', "the transformer interaction policy's checkpoint "
                                        "('': the shipped one)")
    expert_renavigation: bool = param(
        True, 'expert navigation: retry an interaction action that cannot be done where the '
        "agent stands after the expert's route there (false: the expert only navigates)")
    seed: int = param(0, 'seed of the random choices (random horizon, displacement)')
    max_steps: int = param(1000, "the episode's step limit", low=1)
    max_failures: int = param(10, "the episode's failure limit", low=1)
    use_parser_alternatives: bool = param(
        True, "with the parser as subgoal source: fall back on the target parser's next "
        'readings when the map has no sign of its first')
    revisit_readings: bool = param(
        True, 'when an interaction fails at its first action, take the next reading of the '
        'navigation target that the observations (or, with the planner, the map) show')
    instance_retries: int = param(
        2, "how many other instances of a type in view an action refused for its mask ('bad "
        "interact mask') is tried with (0: none)", low=0)
    approach_moves: int = param(
        8, 'planner navigation: moves towards an instance refused for its mask (out of reach) '
        'before its action is tried again, once per interaction subgoal (0: no approach)', low=0)
    skip_empty_handed: bool = param(
        True, 'a PutObject or SliceObject while the agent holds nothing is not tried (it cannot '
        'succeed, and each try would be a failed action)')
    service_timeout_s: float = param(10.0, 'seconds each service call may take', low=0.1)
    state_wait_s: float = param(5.0, 'seconds a run waits for the first agent state', low=0.0)

    def services(self) -> dict[str, Any]:
        """The services this configuration calls, with their types."""
        names = {SIM_STEP}
        names.add(GT_EXPERT_NAVIGATION if self.navigation == 'expert' else PLAN_TO_OBJECT)
        names.update(services_of(SUBGOAL_SOURCES, self.subgoal_source))
        names.update(services_of(INTERACTION_POLICIES, self.interaction_policy))
        names.update(services_of(MASK_SOURCES, self.mask_source))
        return {name: SERVICE_TYPES[name] for name in sorted(names)}


def robot_state(msg: AgentState) -> RobotState:
    return RobotState(float(msg.x), float(msg.y), int(msg.rotation), int(msg.horizon),
                      int(msg.step_count), int(msg.failure_count), bool(msg.episode_done),
                      msg.held_object_type, msg.held_object_id)


class ServiceCaller:
    """Blocking calls from the service thread: a client node spun by its own executor.

    Every client is created up front: a client created just before its first call can be
    answered before the server has matched its response reader, and that answer is lost.
    """

    def __init__(self, owner: Node, timeout_s: float, services: dict[str, Any]) -> None:
        self.node = rclpy.create_node(f'{owner.get_name()}_calls', context=owner.context,
                                      use_global_arguments=False)
        self.executor = SingleThreadedExecutor(context=owner.context)
        self.executor.add_node(self.node)
        self.timeout_s = timeout_s
        self.clients: dict[str, Any] = {}
        for name, srv_type in services.items():
            self.client(srv_type, name)

    def client(self, srv_type: Any, name: str) -> Any:
        if name not in self.clients:
            self.clients[name] = self.node.create_client(srv_type, name)
        return self.clients[name]

    def available(self, srv_type: Any, name: str, timeout_s: float = DISCOVERY_S) -> bool:
        return wait_for_service(self.executor, self.client(srv_type, name), timeout_s)

    def __call__(self, srv_type: Any, name: str, request: Any) -> Any:
        client = self.client(srv_type, name)
        if not client.service_is_ready() and not self.available(srv_type, name):
            raise RobotError(f'service {name} is not available')
        try:
            return call(self.executor, client, request, self.timeout_s)
        except ServiceTimeoutError as err:
            raise RobotError(str(err)) from err

    def destroy(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


class NodeRobot(Robot):
    """The execution phase's robot over the graph's services (see the module docstring)."""

    def __init__(self, node: ExecutionNode, first: AgentState) -> None:
        self.node = node
        self.calls = node.calls
        self._state = robot_state(first)
        self._key = header_ns(first)
        self._stamp = first.header.stamp

    def begin_subgoal(self, subgoal: Any) -> None:
        self.node.pub_subgoal.publish(SubgoalMsg(
            index=int(subgoal.index), type=subgoal.type, target=subgoal.target,
            container=subgoal.container, receptacle=subgoal.receptacle,
            object_ids=list(subgoal.object_ids), instruction=subgoal.instruction,
            source=subgoal.source))

    def state(self) -> RobotState:
        return self._state

    @property
    def stamp_ns(self) -> int:
        """The stamp of the newest step (its camera image carries the same)."""
        return self._key

    def world_to_map(self, x: float, y: float, rotation: int) -> MapPose:
        return self.node.to_map(WorldPose(float(x), float(y), int(rotation)))

    def step(self, action: str, mask: np.ndarray | None = None) -> StepOutcome:
        image = Image() if mask is None else to_image_msg(np.asarray(mask, dtype=bool), 'mono8')
        reply = self.calls(Step, SIM_STEP, Step.Request(action=action, mask=image))
        self._state = robot_state(reply.state)
        if header_ns(reply.state) > self._key:
            self._key, self._stamp = header_ns(reply.state), reply.state.header.stamp
        return StepOutcome(bool(reply.success), reply.message, self._state)

    def plan(self, target: str, container: str, start: MapPose,
             blocked: Sequence[tuple[int, int, int]] = ()) -> PlanOutcome:
        reply = self.calls(PlanToObject, PLAN_TO_OBJECT, PlanToObject.Request(
            target=target, container=container, start_row=int(start.row),
            start_col=int(start.col), start_rotation=int(start.rot), map_stamp=self._stamp,
            blocked_rows=[int(b[0]) for b in blocked], blocked_cols=[int(b[1]) for b in blocked],
            blocked_rotations=[int(b[2]) for b in blocked]))
        if not reply.success:
            return PlanOutcome(False, reply.message, reply.error_code)
        wp = reply.waypoint
        return PlanOutcome(True, reply.message, '', WaypointInfo(
            wp.row, wp.col, wp.rotation, wp.horizon, wp.source, wp.reason), tuple(reply.actions))

    def expert_navigation(self, subgoal_index: int, displacement_cells: int,
                          random_horizon: bool, seed: int) -> ExpertOutcome:
        reply = self.calls(ExpertNavigation, GT_EXPERT_NAVIGATION,
                           ExpertNavigation.Request(subgoal_index=subgoal_index,
                                                    displacement_cells=displacement_cells,
                                                    random_horizon=random_horizon, seed=seed))
        return _expert_outcome(reply)

    def expert_route_to_action(self, action: str, object_id: str,
                               object_type: str) -> ExpertOutcome:
        reply = self.calls(ExpertNavigation, GT_EXPERT_NAVIGATION,
                           ExpertNavigation.Request(action=action, object_id=object_id,
                                                    object_type=object_type))
        return _expert_outcome(reply)


def _expert_outcome(reply: Any) -> ExpertOutcome:
    return ExpertOutcome(bool(reply.success), reply.message, tuple(reply.actions),
                         float(reply.goal_x), float(reply.goal_y), int(reply.goal_rotation),
                         int(reply.goal_horizon))


class ExecutionNode(Node):
    """Runs one execution phase per service call."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('execution_node', **node_kwargs)
        self.params = p = declare_parameters(self, ExecutionParameters)
        self.config = ExecutionConfig(
            navigation=p.navigation, expert_displacement_cells=p.expert_displacement_cells,
            expert_random_horizon=p.expert_random_horizon, horizon_strategy=p.horizon_strategy,
            seed=p.seed, max_steps=p.max_steps, max_failures=p.max_failures,
            use_parser_alternatives=p.use_parser_alternatives,
            revisit_readings=p.revisit_readings, instance_retries=p.instance_retries,
            approach_moves=p.approach_moves, skip_empty_handed=p.skip_empty_handed,
            expert_renavigation=p.expert_renavigation)
        self.state_wait_s = p.state_wait_s
        self._cv = threading.Condition()
        self._episode = EpisodeStart()
        self._latest: AgentState | None = None
        self._image: Image | None = None
        self._robot: NodeRobot | None = None
        topics = MutuallyExclusiveCallbackGroup()
        if (needs_camera(MASK_SOURCES, p.mask_source)  # learned parts only: the newest image
                or needs_camera(INTERACTION_POLICIES, p.interaction_policy)):
            defer(self.create_subscription(Image, '/camera/image_raw', self._on_image,
                                           STEP_QOS, callback_group=topics))
        # read in batches outside the execution phase (the Execute service)
        defer(self.create_subscription(AgentState, '/amslam/agent_state', self._on_state,
                                       STEP_QOS, callback_group=topics))
        self.calls = ServiceCaller(self, p.service_timeout_s, p.services())
        self.masks = MASK_SOURCES.create(p.mask_source, self)
        self.policy = INTERACTION_POLICIES.create(p.interaction_policy, self)
        self.pub_subgoal = self.create_publisher(SubgoalMsg, SUBGOAL_TOPIC, LATCHED_QOS)
        self.create_service(Execute, SERVICE, self._on_execute,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.get_logger().info(
            f'execution_node ready: navigation={p.navigation}'
            f"{' (ORACLE expert)' if p.navigation == 'expert' else ''}, horizon_strategy="
            f'{p.horizon_strategy}, subgoal_source={p.subgoal_source} '
            f'({SUBGOAL_SOURCES.note(p.subgoal_source)}), interaction_policy='
            f'{p.interaction_policy} ({INTERACTION_POLICIES.note(p.interaction_policy)}), '
            f'mask_source={p.mask_source} ({MASK_SOURCES.note(p.mask_source)}), seed={p.seed}; '
            f"calls {', '.join(self.calls.clients)}")

    # -- topics ---------------------------------------------------------------------------------
    @topic_handler
    def _on_state(self, msg: AgentState) -> None:
        with self._cv:
            self._episode.update(int(msg.step_count),
                                 WorldPose(float(msg.x), float(msg.y), int(msg.rotation)))
            if self._latest is None or header_ns(msg) >= header_ns(self._latest):
                self._latest = msg
            self._cv.notify_all()

    @topic_handler
    def _on_image(self, msg: Image) -> None:
        with self._cv:
            if self._image is None or header_ns(msg) >= header_ns(self._image):
                self._image = msg
            self._cv.notify_all()

    def to_map(self, world: WorldPose) -> MapPose:
        with self._cv:
            return self._episode.to_map(world)

    def _wait(self, ready: Any, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        with self._cv:
            while not ready():
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._cv.wait(remaining)
            return True

    # -- the wiring of the parts (amslam_interaction.parts.ExecutionWiring) ----------------------
    def fetch_subgoals(self) -> Any:
        return self.calls(GetSubgoals, GT_SUBGOALS, GetSubgoals.Request())

    def parse_instruction(self, text: str, following: str) -> Any:
        return self.calls(ParseInstruction, PARSE_INSTRUCTION,
                          ParseInstruction.Request(instruction=text, next_instruction=following))

    def parse_task(self, goal_text: str, instructions: list[str]) -> Any:
        return self.calls(ParseTask, PARSE_TASK,
                          ParseTask.Request(goal_text=goal_text, instructions=instructions))

    def fetch_oracle_mask(self, object_type: str, prefer_object_id: str,
                          exclude_object_ids: Sequence[str] = ()) -> MaskReply:
        reply = self.calls(GetObjectMask, GT_OBJECT_MASK, GetObjectMask.Request(
            object_type=object_type, prefer_object_id=prefer_object_id,
            exclude_object_ids=list(exclude_object_ids)))
        if not reply.success:
            return MaskReply(False, reply.message)
        try:
            pixels = from_image_msg(reply.mask, 'mono8')
        except ImageFormatError as err:
            return MaskReply(False, f'bad mask from {GT_OBJECT_MASK}: {err}')
        return MaskReply(True, reply.message, reply.object_id, pixels != 0)

    def latest_image(self) -> tuple[int, np.ndarray] | None:
        robot = self._robot
        want = robot.stamp_ns if robot is not None else 0
        self._wait(lambda: self._image is not None and header_ns(self._image) >= want,
                   self.params.image_wait_s)
        with self._cv:
            msg = self._image
        if msg is None:
            return None
        try:
            return header_ns(msg), from_image_msg(msg, 'rgb8')
        except ImageFormatError as err:
            self.get_logger().error(f'bad /camera/image_raw: {err}')
            return None

    def mask_checkpoint(self) -> str:
        return self.params.mask_checkpoint

    def mask_min_confidence(self) -> float:
        return self.params.mask_min_confidence

    def mask_zoom(self) -> float:
        return self.params.mask_zoom

    def mask_query(self) -> float:
        return self.params.mask_query

    def interaction_checkpoint(self) -> str:
        return self.params.interaction_checkpoint

    def _source(self) -> Any:
        name = self.params.subgoal_source
        for service in services_of(SUBGOAL_SOURCES, name):
            if not self.calls.available(SERVICE_TYPES[service], service):
                raise SubgoalSourceError(f'subgoal_source={name} needs {service}, which is not '
                                         'available')
        return SUBGOAL_SOURCES.create(name, self)

    # -- the service ----------------------------------------------------------------------------
    @service_handler
    def _on_execute(self, request: Execute.Request,
                    response: Execute.Response) -> Execute.Response:
        try:
            self._execute(request, response)
        except (SubgoalSourceError, RobotError, NoEpisodeStartError) as err:
            response.success, response.stop_reason, response.message = False, ERROR, str(err)
        if not response.success:
            self.get_logger().error(f'execution not run: {response.message}')
        return response

    def _execute(self, request: Execute.Request, response: Execute.Response) -> None:
        if not self._wait(lambda: self._latest is not None, self.state_wait_s):
            raise RobotError('no agent state received (is sim_node up and reset?)')
        with self._cv:
            first = self._latest
            assert first is not None  # waited for above
            self._episode.to_map(WorldPose(first.x, first.y, first.rotation))
        try:
            subgoals = self._source().subgoals(list(request.task.instructions),
                                               request.task.goal_text)
        except RobotError as err:
            raise SubgoalSourceError(f'{self.params.subgoal_source} subgoals: {err}') from err
        self._robot = NodeRobot(self, first)
        phase = ExecutionPhase(self._robot, self.masks, self.policy, self.config)
        task = request.task
        result = phase.run(subgoals, episode_key=(int(task.index), int(task.seed)))
        response.success = result.stop_reason != ERROR
        response.message = result.message
        response.stop_reason = result.stop_reason
        response.subgoals_total = result.subgoals_total
        response.subgoals_completed = result.subgoals_completed
        response.log = list(result.log)
        response.waypoints = [WaypointMsg(row=w.row, col=w.col, rotation=w.rotation,
                                          horizon=w.horizon, source=w.source, reason=w.reason)
                              for w in result.waypoints]
        self.get_logger().info(f'{result.message}\n  ' + '\n  '.join(result.log))

    def destroy_node(self) -> None:
        self.calls.destroy()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    spin_node(ExecutionNode, args, threads=2)


if __name__ == '__main__':
    main()
