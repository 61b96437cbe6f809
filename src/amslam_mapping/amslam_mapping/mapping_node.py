"""mapping_node: the Neural SLAM mapping of docs/graph.md on the ROS graph.

Per simulator step it collects the frame topics of one stamp (exact match): ``/camera/image_raw``,
``/amslam/agent_state`` and, for the ORACLE predictor and detector, ``/sim/gt/depth`` and
``/sim/gt/instance_ids`` (with the latched ``/sim/gt/instance_table``). For each complete frame it
feeds :class:`amslam_mapping.pipeline.MappingPipeline` (semantic map, explored area, small-object
store) and publishes, with the frame's stamp, ``/amslam/semantic_map``, ``/map``,
``/amslam/explored_area`` and ``/amslam/small_objects`` (all latched). The published semantic map
includes the frames of the current pose (:meth:`MappingPipeline.current_map`).

The map's start pose is the first agent state with ``step_count == 0`` after
``/amslam/mapping/reset`` (std_srvs/Trigger) or start-up; frames before it are skipped. The
explored area is marked at the episode's first frame and at the frames produced by the
exploration policy's own actions (``/amslam/exploration/cmd`` with ``injected`` false; the
paper masks injected steps); every other frame only moves the agent marker.

Parameters: ``local_predictor`` (``oracle``), ``detector`` (``oracle``), ``small_object_tau``
(0.8), ``oracle_fill_blind_rows`` (1: the row right ahead of the agent, below the view at the
zigzag's horizons, takes the navigability of the row beyond it where nothing was seen; see
OracleLocalPredictor; 0 = strictly what the pixels show), ``timing_log_every`` (0: off; N: log
the mean time per frame of each stage every N frames). The oracles read ground truth; sim_node
must run with ``publish_ground_truth:=true``.
"""

from __future__ import annotations

from typing import Any

from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger

from amslam_common.conversions import ImageFormatError, from_image_msg
from amslam_common.episode_start import EpisodeStart
from amslam_common.map_frame import WorldPose
from amslam_common.spin import spin_node
from amslam_common.stage_timer import StageTimer
from amslam_mapping.detector import OracleDetector
from amslam_mapping.local_predictor import OracleLocalPredictor
from amslam_mapping.map_messages import (
    explored_to_msg,
    occupancy_to_msg,
    semantic_map_to_msg,
    store_to_msg,
)
from amslam_mapping.observations import Frame
from amslam_mapping.occupancy import observed_cells, occupancy_grid
from amslam_mapping.pipeline import MappingPipeline
from amslam_mapping.stamp_grouping import StampedHistory, StampGroup, StampGrouper, stamp_key
from amslam_msgs.msg import (
    AgentState,
    ExplorationCommand,
    ExploredArea,
    InstanceTable,
    SemanticMap,
    SmallObjectObservations,
)

STEP_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
RESET_SERVICE = '/amslam/mapping/reset'
ORACLE = 'oracle'
FRAME_STREAMS = ('rgb', 'state', 'depth', 'ids')
MAX_WAIT_FRAMES = 10
# The latched table is published once per step: a deeper reader history keeps every step's
# (a depth-1 reader keeps only the newest when several arrive between two callbacks).
TABLE_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
TABLES_KEPT = 64


def _key(header: Any) -> int:
    return stamp_key(header.stamp.sec, header.stamp.nanosec)


class MappingNode(Node):
    """Frames in, semantic map / occupancy / explored area / sightings out."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('mapping_node', **node_kwargs)
        predictor = str(self.declare_parameter('local_predictor', ORACLE).value)
        detector = str(self.declare_parameter('detector', ORACLE).value)
        tau = float(self.declare_parameter('small_object_tau', 0.8).value)
        fill = int(self.declare_parameter('oracle_fill_blind_rows', 1).value)
        self.timing_every = int(self.declare_parameter('timing_log_every', 0).value)
        self.timer = StageTimer('frame')
        self.ages = StageTimer('frame')
        for name, value in (('local_predictor', predictor), ('detector', detector)):
            if value != ORACLE:
                raise ValueError(f"{name} '{value}' is not available (only 'oracle')")
        if not 0.0 <= tau <= 1.0:
            raise ValueError(f'small_object_tau must be in [0, 1], got {tau}')
        self.predictor = OracleLocalPredictor({}, fill_blind_rows=fill)
        self.detector = OracleDetector({})
        self.pipeline = MappingPipeline(self.predictor, self.detector, tau=tau)
        self.grouper = StampGrouper(FRAME_STREAMS)
        self.tables = StampedHistory(keep=TABLES_KEPT)
        self._table: dict[int, tuple[str, str]] | None = None
        self._tables_per_step = False
        self._waiting: list[StampGroup] = []
        self.episode = EpisodeStart()
        self._start_key = -1
        self._commands: dict[int, tuple[str, bool]] = {}
        self._seq_used: set[int] = set()
        self._warned: set[str] = set()
        self._arrived: dict[str, int] = {}
        self._make_publishers()
        self._make_subscriptions()
        self.create_service(Trigger, RESET_SERVICE, self._on_reset)
        self.get_logger().info(
            f'mapping_node ready: local_predictor={predictor} (ORACLE: ground-truth depth and '
            f'instance ids, {fill} blind row(s) filled), detector={detector} (ORACLE: '
            f'ground-truth masks), tau={tau}')

    # -- set-up ---------------------------------------------------------------------------------
    def _make_publishers(self) -> None:
        self.pub_map = self.create_publisher(SemanticMap, '/amslam/semantic_map', LATCHED_QOS)
        self.pub_grid = self.create_publisher(OccupancyGrid, '/map', LATCHED_QOS)
        self.pub_explored = self.create_publisher(ExploredArea, '/amslam/explored_area',
                                                  LATCHED_QOS)
        self.pub_objects = self.create_publisher(SmallObjectObservations,
                                                 '/amslam/small_objects', LATCHED_QOS)

    def _make_subscriptions(self) -> None:
        for stream, topic in (('rgb', '/camera/image_raw'), ('depth', '/sim/gt/depth'),
                              ('ids', '/sim/gt/instance_ids')):
            self.create_subscription(Image, topic, self._collector(stream), STEP_QOS)
        self.create_subscription(AgentState, '/amslam/agent_state', self._collector('state'),
                                 STEP_QOS)
        self.create_subscription(InstanceTable, '/sim/gt/instance_table', self._on_table,
                                 TABLE_QOS)
        self.create_subscription(ExplorationCommand, '/amslam/exploration/cmd', self._on_command,
                                 STEP_QOS)

    # -- callbacks ------------------------------------------------------------------------------
    def _age_s(self, stamp_ns: int) -> float:
        """Seconds since a step's stamp (sim_node stamps a step when it starts rendering)."""
        return (self.get_clock().now().nanoseconds - stamp_ns) * 1e-9

    def _collector(self, stream: str) -> Any:
        def on_message(msg: Any) -> None:
            self._arrived[stream] = self._arrived.get(stream, 0) + 1
            if self.timing_every > 0:
                self.ages.add(f'{stream} arrived', self._age_s(_key(msg.header)))
            if stream == 'state' and self._arrived['state'] >= 2 and not (
                    self._arrived.get('depth') and self._arrived.get('ids')):
                self._warn_once('no-gt', 'agent states arrive but no /sim/gt/depth or '
                                '/sim/gt/instance_ids: the ORACLE predictor needs sim_node '
                                'with publish_ground_truth:=true; no map is made until then')
            result = self.grouper.add(stream, _key(msg.header), msg)
            for stamp in result.dropped:
                self._warn_once('dropped', f'frame {stamp} never became complete (got only '
                                'some of rgb, agent state, GT depth, GT ids); is sim_node '
                                'running with publish_ground_truth:=true? Skipping such frames.')
            self._waiting.extend(result.ready)
            self._drain()
        return on_message

    def _on_table(self, msg: InstanceTable) -> None:
        n = len(msg.ids)
        if len(msg.object_ids) != n or len(msg.object_types) != n:
            self.get_logger().error(f'instance table with {n} ids, {len(msg.object_ids)} '
                                    f'objectIds and {len(msg.object_types)} types: ignored')
            return
        table = {int(i): (oid, otype) for i, oid, otype in
                 zip(msg.ids, msg.object_ids, msg.object_types, strict=True)}
        self.tables.add(_key(msg.header), table)
        self._drain()

    def _on_command(self, msg: ExplorationCommand) -> None:
        self._commands[int(msg.seq)] = (msg.action, not msg.injected)
        self._drain()

    def _on_reset(self, _: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.pipeline.reset()
        self.grouper.clear()
        self._waiting.clear()
        self.episode.reset()
        self._commands.clear()
        self._seq_used.clear()
        response.success = True
        response.message = 'map cleared; the next agent state with step_count 0 starts the map'
        self.get_logger().info(response.message)
        return response

    # -- per frame ------------------------------------------------------------------------------
    def _drain(self) -> None:
        """Process released frames in order. A frame waits (for at most MAX_WAIT_FRAMES frames
        behind it) for its instance table (a new episode's first frame: one of this episode;
        once sim_node is seen to publish one per step: the one of its stamp, or any later one)
        and, when it answers an exploration command, for that command (topics are not ordered
        among each other: the frame may overtake the command)."""
        while self._waiting:
            group = self._waiting[0]
            ready = self._table_ready(group) and self._command_ready(group)
            if not ready and len(self._waiting) <= MAX_WAIT_FRAMES:
                return
            self._waiting.pop(0)
            try:
                self._process(group)
            except (ImageFormatError, ValueError) as err:
                self.get_logger().error(f'frame {group.stamp} skipped: {err}')

    def _table_ready(self, group: StampGroup) -> bool:
        state = group.items['state']
        if self.episode.starts_episode(state.step_count):
            return self.tables.latest(group.stamp, self._start_key) is not None
        if self._tables_per_step and self.tables.newest_stamp() < group.stamp:
            return False  # its own table is still on its way
        return self.tables.latest(group.stamp) is not None

    def _command_ready(self, group: StampGroup) -> bool:
        seq = int(group.items['state'].command_seq)
        return seq <= 0 or seq in self._seq_used or seq in self._commands

    def _process(self, group: StampGroup) -> None:
        state: AgentState = group.items['state']
        world = WorldPose(float(state.x), float(state.y), int(state.rotation))
        had_start = self.episode.start is not None
        if self.episode.update(int(state.step_count), world):
            self._begin_episode(group.stamp, had_start)
        if self.episode.start is None:
            self._warn_once('no-start', 'frames before the first agent state with step_count 0 '
                            'are skipped (waiting for an episode start)')
            return
        timer = self.timer
        with timer('table'):
            self._use_table(group.stamp)
            if self.tables.latest(group.stamp, group.stamp - 1) is not None:
                self._tables_per_step = True
        with timer('decode'):
            frame = self._frame(group, state)
        pose = self.episode.to_map(world)
        with timer('observe'):
            self.pipeline.observe(frame, pose, world, step=int(state.step_count))
        with timer('explored'):
            if self._marks_explored(state):
                self.pipeline.mark_explored(pose)
            else:
                self.pipeline.explored.set_pose(pose)
        self._publish(state.header.stamp)
        timer.count()
        self.ages.add('at publication', self._age_s(group.stamp))
        self.ages.count()
        if self.timing_every > 0 and timer.units >= self.timing_every:
            self.get_logger().info(f'timing {timer.report()}; age of the step (since its stamp) '
                                   f'{self.ages.report(total=False)}')

    def _begin_episode(self, stamp: int, had_start: bool) -> None:
        if had_start:
            self.get_logger().warning('a new episode started without /amslam/mapping/reset: '
                                      'starting a new map')
        self.pipeline.reset()
        self._seq_used.clear()
        self._start_key = stamp
        self.get_logger().info(f'map started at world pose {tuple(self.episode.start)}')

    def _use_table(self, stamp: int) -> None:
        """The instance table of the frame's step; the oracles only see it when it changed
        (sim_node publishes one per step; a new one drops the predictor's memoised counts)."""
        table = self.tables.latest(stamp)
        if table is None:
            raise ValueError('no instance table received yet (/sim/gt/instance_table)')
        if table != self._table:
            self.predictor.set_id_table(table)
            self.detector.set_id_table(table)
            self._table = table

    @staticmethod
    def _frame(group: StampGroup, state: AgentState) -> Frame:
        rgb = from_image_msg(group.items['rgb'], 'rgb8')
        depth = from_image_msg(group.items['depth'], '32FC1')
        ids = from_image_msg(group.items['ids'], '32SC1')
        if not rgb.shape[:2] == depth.shape == ids.shape:
            raise ValueError(f'image sizes differ: rgb {rgb.shape[:2]}, depth {depth.shape}, '
                             f'ids {ids.shape}')
        return Frame(int(state.horizon), rgb, depth, ids)

    def _marks_explored(self, state: AgentState) -> bool:
        """The episode's first frame, and the frame answering a policy (not injected) command.

        /sim/step frames carry the last command's seq again: only the first frame with a seq,
        and only if it did that command's action, answers it (a Stop gets no frame at all).
        """
        if state.step_count == 0:
            return True
        seq = int(state.command_seq)
        if seq <= 0 or seq in self._seq_used:
            return False
        self._seq_used.add(seq)
        action, by_policy = self._commands.get(seq, ('', False))
        return by_policy and action == state.last_action

    def _publish(self, stamp: Any) -> None:
        timer = self.timer
        with timer('preview'):
            current = self.pipeline.current_map()
        explored = self.pipeline.explored
        with timer('publish map'):
            self.pub_map.publish(semantic_map_to_msg(current.confidences, stamp))
        with timer('publish grid'):
            grid = occupancy_grid(current.navigable(),
                                  observed_cells(current.confidences,
                                                 explored.allocentric(False)))
            self.pub_grid.publish(occupancy_to_msg(grid, stamp))
        with timer('publish explored, sightings'):
            self.pub_explored.publish(explored_to_msg(explored, stamp))
            self.pub_objects.publish(store_to_msg(self.pipeline.store, stamp))

    def _warn_once(self, key: str, message: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(message)


def main(args: list[str] | None = None) -> None:
    spin_node(MappingNode, args)


if __name__ == '__main__':
    main()
