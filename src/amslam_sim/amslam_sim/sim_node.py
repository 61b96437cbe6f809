"""sim_node: the household simulator on the ROS graph.

Services /sim/reset, /sim/step, /sim/evaluate and, for oracle variants, /sim/gt/subgoals,
/sim/gt/object_mask, /sim/gt/expert_navigation. Executes /amslam/exploration/cmd commands. After
the reset and every step it publishes the frame topics, all with the step's stamp and the agent
state last (docs/graph.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import CameraInfo, Image

from amslam_common.conversions import ImageFormatError, mask_from_msg, to_image_msg
from amslam_common.params import declare_parameters, param
from amslam_common.qos import LATCHED_QOS, STEP_LATCHED_QOS, STEP_QOS
from amslam_common.services import service_handler, topic_handler
from amslam_common.spin import spin_node
from amslam_msgs.msg import AgentState, ExplorationCommand, InstanceTable, Subgoal, Task
from amslam_msgs.srv import Evaluate, ExpertNavigation, GetObjectMask, GetSubgoals, Reset, Step
from amslam_sim.alfred.data import SPLIT_PREFIX, has_data
from amslam_sim.alfred.replica import BackgroundPreload
from amslam_sim.alfred.replica import provider as alfred_provider
from amslam_sim.benchmark.registry import TaskSpec
from amslam_sim.render.appearance import APPEARANCES
from amslam_sim.session import EpisodeSession, SessionError
from amslam_sim.simulator import SimConfig
from amslam_sim.world.agent import AgentState as SimAgentState


@dataclass(frozen=True)
class SimParameters:
    """sim_node's parameters (all read-only: they shape the topics and services it offers)."""

    image_width: int = param(300, 'camera image width in pixels', low=16, high=2048)
    image_height: int = param(300, 'camera image height in pixels', low=16, high=2048)
    publish_ground_truth: bool = param(
        False, 'publish ORACLE topics /sim/gt/depth, /sim/gt/instance_ids, /sim/gt/instance_table')
    oracle_services: bool = param(
        True, 'offer the ORACLE services /sim/gt/subgoals, /sim/gt/object_mask, '
        '/sim/gt/expert_navigation')
    publish_topdown: bool = param(False, 'with publish_ground_truth: the ORACLE top-down view '
                                  '/sim/gt/topdown after every step')
    appearance: str = param('varied', 'camera look: varied (materials per instance, texture, '
                            'lighting, sensor noise) or flat (one colour per type)',
                            choices=APPEARANCES)
    preload_alfred: bool = param(True, 'read the ALFRED data in the background at start (when '
                                 'there is a data directory), so that the first alfred_* reset '
                                 'is quick')


def task_msg(task: TaskSpec) -> Task:
    return Task(task_id=task.task_id, task_type=task.task_type, goal_text=task.goal_text,
                instructions=list(task.instructions), scene_id=task.scene_id, split=task.split,
                index=task.index, seed=task.seed, expert_steps=task.expert_steps)


def state_msg(state: SimAgentState, action: str, success: bool, message: str,
              seq: int) -> AgentState:
    return AgentState(
        x=float(state.x), y=float(state.y), rotation=int(state.rotation_deg),
        horizon=int(state.horizon_deg), held_object_type=state.held_type or '',
        held_object_id=state.held_object or '', step_count=state.step_count,
        failure_count=state.failure_count, episode_done=state.done, last_action=action,
        last_action_success=success, last_message=message, command_seq=seq)


def yaw_quaternion(rotation_deg: int) -> Quaternion:
    """REP-103 orientation of a clockwise-from-north rotation (yaw = 90 - rotation)."""
    yaw = math.radians(90 - rotation_deg)
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


class SimNode(Node):
    """Serves one episode at a time of any benchmark split."""

    def __init__(self) -> None:
        super().__init__('sim_node')
        self.params = declare_parameters(self, SimParameters)
        width, height = self.params.image_width, self.params.image_height
        self.publish_gt = self.params.publish_ground_truth
        self.oracle = self.params.oracle_services
        self.publish_topdown = self.params.publish_topdown
        self.session = EpisodeSession(SimConfig(width=width, height=height,
                                                appearance=self.params.appearance))
        self.preload: BackgroundPreload | None = None
        if self.params.preload_alfred and has_data():
            self.preload = BackgroundPreload(alfred_provider()).start()
            self.get_logger().info('reading the ALFRED data in the background')
        self._last_stamp_ns = 0
        self._last_seq = 0
        self._make_publishers()
        self.create_service(Reset, '/sim/reset', self.on_reset)
        self.create_service(Step, '/sim/step', self.on_step)
        self.create_service(Evaluate, '/sim/evaluate', self.on_evaluate)
        if self.oracle:
            self.create_service(GetSubgoals, '/sim/gt/subgoals', self.on_subgoals)
            self.create_service(GetObjectMask, '/sim/gt/object_mask', self.on_object_mask)
            self.create_service(ExpertNavigation, '/sim/gt/expert_navigation', self.on_expert)
        self.create_subscription(ExplorationCommand, '/amslam/exploration/cmd', self.on_command,
                                 STEP_QOS)
        self.get_logger().info(f'sim_node ready ({width}x{height} {self.params.appearance}, '
                               'ground truth topics '
                               f"{'on' if self.publish_gt else 'off'}, oracle services "
                               f"{'on' if self.oracle else 'off'})")

    def _make_publishers(self) -> None:
        self.pub_image = self.create_publisher(Image, '/camera/image_raw', STEP_QOS)
        self.pub_info = self.create_publisher(CameraInfo, '/camera/camera_info', LATCHED_QOS)
        self.pub_odom = self.create_publisher(Odometry, '/odom', STEP_QOS)
        self.pub_state = self.create_publisher(AgentState, '/amslam/agent_state',
                                               STEP_LATCHED_QOS)
        self.pub_task = self.create_publisher(Task, '/amslam/task', LATCHED_QOS)
        if self.publish_gt:
            self.pub_depth = self.create_publisher(Image, '/sim/gt/depth', STEP_QOS)
            self.pub_ids = self.create_publisher(Image, '/sim/gt/instance_ids', STEP_QOS)
            self.pub_table = self.create_publisher(InstanceTable, '/sim/gt/instance_table',
                                                   LATCHED_QOS)
            if self.publish_topdown:
                self.pub_topdown = self.create_publisher(Image, '/sim/gt/topdown', STEP_QOS)

    # -- services -------------------------------------------------------------------------------
    @service_handler
    def on_reset(self, request: Reset.Request, response: Reset.Response) -> Reset.Response:
        preload = self.preload
        if preload is not None and request.split.startswith(SPLIT_PREFIX) and preload.running:
            self.get_logger().info(
                f'reset {request.split} {request.index} waits for the ALFRED data, being read in '
                f'the background for {preload.running_for_s():.1f} s so far')
            preload.wait()
            self.get_logger().info(f'ALFRED data read ({preload.seconds:.1f} s); resetting')
        try:
            task = self.session.reset(request.split, int(request.index), int(request.seed))
        except SessionError as error:
            response.success, response.message = False, str(error)
            return response
        self._last_seq = 0
        response.success = True
        response.message = f'{task.scene_id}: {task.task_type}'
        response.task = task_msg(task)
        self.pub_task.publish(response.task)
        self._publish_frame('Reset', True, response.message, 0)
        return response

    @service_handler
    def on_step(self, request: Step.Request, response: Step.Response) -> Step.Response:
        ok, message, state = self._execute(request.action, request.mask, seq=0)
        response.success, response.message = ok, message
        if state is not None:
            response.state = state
        return response

    @topic_handler
    def on_command(self, msg: ExplorationCommand) -> None:
        if msg.seq <= self._last_seq:
            self.get_logger().warning(f'ignoring exploration command seq {msg.seq} '
                                      f'(last was {self._last_seq})')
            return
        self._last_seq = msg.seq
        if msg.action == 'Stop':
            return
        ok, message, _ = self._execute(msg.action, Image(), seq=msg.seq)
        if not ok:
            self.get_logger().debug(f'command {msg.seq} {msg.action} failed: {message}')

    def _execute(self, action: str, mask_msg: Image, seq: int) -> tuple[bool, str, Any]:
        if self.session.task is None:
            return False, 'no episode: call /sim/reset first', None
        cfg = self.session.config
        try:
            mask = mask_from_msg(mask_msg, cfg.height, cfg.width)
        except ImageFormatError as error:
            return False, f'bad mask: {error}', None
        result = self.session.step(action, mask)
        if result.error is not None:  # bad input: nothing happened, nothing to publish
            return False, result.message, state_msg(result.state, action, False, result.message,
                                                    seq)
        state = self._publish_frame(action, result.success, result.message, seq)
        return result.success, result.message, state

    @service_handler
    def on_evaluate(self, _: Evaluate.Request, response: Evaluate.Response) -> Evaluate.Response:
        try:
            status = self.session.evaluate()
        except SessionError as error:
            response.success, response.message = False, str(error)
            return response
        state = self.session.sim.state
        task = self.session.task
        response.success = True
        response.task_success = status.success
        response.goal_conditions_met, response.goal_conditions_total = status.met, status.total
        response.steps, response.failures = state.step_count, state.failure_count
        response.expert_steps = task.expert_steps if task is not None else 0
        return response

    @service_handler
    def on_subgoals(self, _: GetSubgoals.Request,
                    response: GetSubgoals.Response) -> GetSubgoals.Response:
        try:
            subgoals = self.session.gt_subgoals()
        except SessionError as error:
            response.success, response.message = False, str(error)
            return response
        response.success = True
        response.subgoals = [Subgoal(index=s.index, type=s.type, target=s.target,
                                     container=s.container, receptacle=s.receptacle,
                                     object_ids=list(s.object_ids), instruction=s.instruction,
                                     source='oracle')
                             for s in subgoals]
        return response

    @service_handler
    def on_object_mask(self, request: GetObjectMask.Request,
                       response: GetObjectMask.Response) -> GetObjectMask.Response:
        try:
            found = self.session.gt_object_mask(request.object_type, request.prefer_object_id,
                                                tuple(request.exclude_object_ids))
        except SessionError as error:
            response.success, response.message = False, str(error)
            return response
        response.success, response.object_id, response.area = True, found.object_id, found.area
        response.mask = to_image_msg(found.mask.astype('uint8') * 255, 'mono8')
        return response

    @service_handler
    def on_expert(self, request: ExpertNavigation.Request,
                  response: ExpertNavigation.Response) -> ExpertNavigation.Response:
        try:
            if request.action:
                route = self.session.expert_route_to_action(request.action, request.object_id,
                                                            request.object_type)
            else:
                route = self.session.expert_navigation(
                    int(request.subgoal_index), int(request.displacement_cells),
                    bool(request.random_horizon), int(request.seed))
        except SessionError as error:
            response.success, response.message = False, str(error)
            return response
        response.success, response.actions = True, list(route.actions)
        response.goal_x, response.goal_y = route.x, route.y
        response.goal_rotation, response.goal_horizon = route.rotation_deg, route.horizon_deg
        return response

    # -- publishing -----------------------------------------------------------------------------
    def _next_stamp(self) -> Any:
        now = self.get_clock().now().nanoseconds
        self._last_stamp_ns = max(now, self._last_stamp_ns + 1)
        return Time(nanoseconds=self._last_stamp_ns).to_msg()

    def _publish_frame(self, action: str, success: bool, message: str, seq: int) -> AgentState:
        stamp = self._next_stamp()
        obs = self.session.observe()
        state = self.session.sim.state
        if self.publish_gt:
            self._publish_instance_table(stamp)
            self._publish_image(self.pub_depth, obs.depth, '32FC1', stamp)
            self._publish_image(self.pub_ids, obs.instance_ids, '32SC1', stamp)
            if self.publish_topdown:
                self._publish_image(self.pub_topdown, self.session.sim.topdown(), 'rgb8', stamp)
        self._publish_image(self.pub_image, obs.rgb, 'rgb8', stamp)
        # for viewers only: built while someone listens (the latched camera info also at each
        # episode's first frame, for those who join later)
        if state.step_count == 0 or self.pub_info.get_subscription_count() > 0:
            self.pub_info.publish(self._camera_info(stamp))
        if self.pub_odom.get_subscription_count() > 0:
            self.pub_odom.publish(self._odometry(state, stamp))
        msg = state_msg(state, action, success, message, seq)
        msg.header.stamp, msg.header.frame_id = stamp, 'map'
        self.pub_state.publish(msg)
        return msg

    def _publish_image(self, publisher: Any, array: Any, encoding: str, stamp: Any) -> None:
        msg = to_image_msg(array, encoding)
        msg.header.stamp, msg.header.frame_id = stamp, 'camera'
        publisher.publish(msg)

    def _publish_instance_table(self, stamp: Any) -> None:
        """The id table of this step (slicing adds instances), latched, with the step's stamp."""
        table = self.session.sim.instance_table()
        ids = sorted(table)
        msg = InstanceTable(ids=ids, object_ids=[table[i].object_id for i in ids],
                            object_types=[table[i].object_type for i in ids])
        msg.header.stamp = stamp
        self.pub_table.publish(msg)

    def _camera_info(self, stamp: Any) -> CameraInfo:
        cfg = self.session.config
        focal = (cfg.width / 2) / math.tan(math.radians(cfg.fov_deg / 2))
        cx, cy = (cfg.width - 1) / 2, (cfg.height - 1) / 2
        info = CameraInfo(width=cfg.width, height=cfg.height, distortion_model='plumb_bob')
        info.header.stamp, info.header.frame_id = stamp, 'camera'
        info.d = [0.0] * 5
        info.k = [focal, 0.0, cx, 0.0, focal, cy, 0.0, 0.0, 1.0]
        info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        info.p = [focal, 0.0, cx, 0.0, 0.0, focal, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
        return info

    def _odometry(self, state: SimAgentState, stamp: Any) -> Odometry:
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id = stamp, 'odom'
        odom.child_frame_id = 'base_link'
        odom.pose.pose.position.x, odom.pose.pose.position.y = float(state.x), float(state.y)
        odom.pose.pose.orientation = yaw_quaternion(state.rotation_deg)
        return odom


def main(args: list[str] | None = None) -> None:
    spin_node(SimNode, args)


if __name__ == '__main__':
    main()
