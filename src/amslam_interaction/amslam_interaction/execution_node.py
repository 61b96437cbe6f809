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

Parameters: ``navigation`` (``planner`` | ``expert``), ``expert_displacement_cells`` (0),
``expert_random_horizon`` (false), ``horizon_strategy`` (``search`` | ``random``),
``subgoal_source`` (``oracle`` | ``parser``), ``interaction_policy`` (``oracle``), ``seed`` (0),
``max_steps`` (1000), ``max_failures`` (10), ``use_parser_alternatives`` (true: with the parser
as subgoal source, fall back on the target parser's next readings when the map has no sign of its
first), ``service_timeout_s`` (10.0), ``state_wait_s`` (5.0: how long a run waits for the first
agent state).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image

from amslam_common.calls import ServiceTimeoutError, call, wait_for_service
from amslam_common.conversions import ImageFormatError, from_image_msg, to_image_msg
from amslam_common.episode_start import EpisodeStart, NoEpisodeStartError
from amslam_common.map_frame import MapPose, WorldPose
from amslam_common.spin import spin_node
from amslam_interaction.execution import (
    ERROR,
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
from amslam_interaction.interaction_policy import (
    MaskReply,
    OracleInteractionPolicy,
    OracleMaskSource,
)
from amslam_interaction.subgoal_source import (
    OracleSubgoalSource,
    ParserSubgoalSource,
    SubgoalSource,
    SubgoalSourceError,
)
from amslam_mapping.stamp_grouping import stamp_key
from amslam_msgs.msg import AgentState
from amslam_msgs.msg import Waypoint as WaypointMsg
from amslam_msgs.srv import (
    Execute,
    ExpertNavigation,
    GetObjectMask,
    GetSubgoals,
    ParseInstruction,
    PlanToObject,
    Step,
)

STEP_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
SERVICE = '/amslam/execution/run'
SUBGOAL_SOURCES = ('oracle', 'parser')
INTERACTION_POLICIES = ('oracle',)
DISCOVERY_S = 2.0
USED_SERVICES: dict[str, Any] = {
    '/sim/step': Step, '/sim/gt/subgoals': GetSubgoals, '/sim/gt/object_mask': GetObjectMask,
    '/sim/gt/expert_navigation': ExpertNavigation, '/amslam/plan_to_object': PlanToObject,
    '/amslam/parse_instruction': ParseInstruction,
}


def _key(header: Any) -> int:
    return stamp_key(header.stamp.sec, header.stamp.nanosec)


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
        self._key = _key(first.header)
        self._stamp = first.header.stamp

    def state(self) -> RobotState:
        return self._state

    def world_to_map(self, x: float, y: float, rotation: int) -> MapPose:
        return self.node.to_map(WorldPose(float(x), float(y), int(rotation)))

    def step(self, action: str, mask: np.ndarray | None = None) -> StepOutcome:
        image = Image() if mask is None else to_image_msg(np.asarray(mask, dtype=bool), 'mono8')
        reply = self.calls(Step, '/sim/step', Step.Request(action=action, mask=image))
        self._state = robot_state(reply.state)
        if _key(reply.state.header) > self._key:
            self._key, self._stamp = _key(reply.state.header), reply.state.header.stamp
        return StepOutcome(bool(reply.success), reply.message, self._state)

    def plan(self, target: str, container: str, start: MapPose,
             blocked: Sequence[tuple[int, int, int]] = ()) -> PlanOutcome:
        reply = self.calls(PlanToObject, '/amslam/plan_to_object', PlanToObject.Request(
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
        reply = self.calls(ExpertNavigation, '/sim/gt/expert_navigation',
                           ExpertNavigation.Request(subgoal_index=subgoal_index,
                                                    displacement_cells=displacement_cells,
                                                    random_horizon=random_horizon, seed=seed))
        return _expert_outcome(reply)

    def expert_route_to_action(self, action: str, object_id: str,
                               object_type: str) -> ExpertOutcome:
        reply = self.calls(ExpertNavigation, '/sim/gt/expert_navigation',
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
        self.config = ExecutionConfig(
            navigation=str(self.declare_parameter('navigation', 'planner').value),
            expert_displacement_cells=int(
                self.declare_parameter('expert_displacement_cells', 0).value),
            expert_random_horizon=bool(
                self.declare_parameter('expert_random_horizon', False).value),
            horizon_strategy=str(self.declare_parameter('horizon_strategy', 'search').value),
            seed=int(self.declare_parameter('seed', 0).value),
            max_steps=int(self.declare_parameter('max_steps', 1000).value),
            max_failures=int(self.declare_parameter('max_failures', 10).value),
            use_parser_alternatives=bool(
                self.declare_parameter('use_parser_alternatives', True).value))
        self.subgoal_source = str(self.declare_parameter('subgoal_source', 'oracle').value)
        self.policy_name = str(self.declare_parameter('interaction_policy', 'oracle').value)
        timeout_s = float(self.declare_parameter('service_timeout_s', 10.0).value)
        self.state_wait_s = float(self.declare_parameter('state_wait_s', 5.0).value)
        if self.subgoal_source not in SUBGOAL_SOURCES:
            raise ValueError(f"subgoal_source '{self.subgoal_source}' is not one of "
                             f"{', '.join(SUBGOAL_SOURCES)}")
        if self.policy_name not in INTERACTION_POLICIES:
            raise ValueError(f"interaction_policy '{self.policy_name}' is not available "
                             f"(only {', '.join(INTERACTION_POLICIES)})")
        self._cv = threading.Condition()
        self._episode = EpisodeStart()
        self._latest: AgentState | None = None
        topics = MutuallyExclusiveCallbackGroup()
        self.create_subscription(AgentState, '/amslam/agent_state', self._on_state, STEP_QOS,
                                 callback_group=topics)
        self.calls = ServiceCaller(self, timeout_s, USED_SERVICES)
        self.masks = OracleMaskSource(self._fetch_mask)
        self.policy = OracleInteractionPolicy()
        self.create_service(Execute, SERVICE, self._on_execute,
                            callback_group=MutuallyExclusiveCallbackGroup())
        c = self.config
        self.get_logger().info(
            f'execution_node ready: navigation={c.navigation}'
            f"{' (ORACLE expert)' if c.navigation == 'expert' else ''}, horizon_strategy="
            f'{c.horizon_strategy}, subgoal_source={self.subgoal_source}'
            f"{' (ORACLE)' if self.subgoal_source == 'oracle' else ''}, interaction_policy="
            f'{self.policy_name} (ORACLE), masks ORACLE (/sim/gt/object_mask), seed={c.seed}')

    # -- topics ---------------------------------------------------------------------------------
    def _on_state(self, msg: AgentState) -> None:
        with self._cv:
            self._episode.update(int(msg.step_count),
                                 WorldPose(float(msg.x), float(msg.y), int(msg.rotation)))
            if self._latest is None or _key(msg.header) >= _key(self._latest.header):
                self._latest = msg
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

    # -- services used --------------------------------------------------------------------------
    def _fetch_mask(self, object_type: str, prefer_object_id: str) -> MaskReply:
        reply = self.calls(GetObjectMask, '/sim/gt/object_mask', GetObjectMask.Request(
            object_type=object_type, prefer_object_id=prefer_object_id))
        if not reply.success:
            return MaskReply(False, reply.message)
        try:
            pixels = from_image_msg(reply.mask, 'mono8')
        except ImageFormatError as err:
            return MaskReply(False, f'bad mask from /sim/gt/object_mask: {err}')
        return MaskReply(True, reply.message, reply.object_id, pixels != 0)

    def _source(self) -> SubgoalSource:
        if self.subgoal_source == 'oracle':
            return OracleSubgoalSource(lambda: self.calls(
                GetSubgoals, '/sim/gt/subgoals', GetSubgoals.Request()))
        if not self.calls.available(ParseInstruction, '/amslam/parse_instruction'):
            raise SubgoalSourceError('subgoal_source=parser needs /amslam/parse_instruction '
                                     '(parser_node), which is not available')
        return ParserSubgoalSource(lambda text, following: self.calls(
            ParseInstruction, '/amslam/parse_instruction',
            ParseInstruction.Request(instruction=text, next_instruction=following)))

    # -- the service ----------------------------------------------------------------------------
    def _on_execute(self, request: Execute.Request,
                    response: Execute.Response) -> Execute.Response:
        try:
            self._execute(request, response)
        except (SubgoalSourceError, RobotError, NoEpisodeStartError) as err:
            response.success, response.stop_reason, response.message = False, ERROR, str(err)
        except Exception as err:  # keep serving whatever one request does
            self.get_logger().error(f'execution failed: {err!r}')
            response.success, response.stop_reason = False, ERROR
            response.message = f'internal error: {err!r}'
        if not response.success:
            self.get_logger().error(f'execution not run: {response.message}')
        return response

    def _execute(self, request: Execute.Request, response: Execute.Response) -> None:
        if not self._wait(lambda: self._latest is not None, self.state_wait_s):
            raise RobotError('no agent state received (is sim_node up and reset?)')
        with self._cv:
            first = self._latest
            self._episode.to_map(WorldPose(first.x, first.y, first.rotation))
        try:
            subgoals = self._source().subgoals(list(request.task.instructions))
        except RobotError as err:
            raise SubgoalSourceError(f'{self.subgoal_source} subgoals: {err}') from err
        phase = ExecutionPhase(NodeRobot(self, first), self.masks, self.policy, self.config)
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
