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

The synchronisation of the frame topics is :class:`amslam_mapping.frame_sync.FrameSync` (a pure
core); this node converts messages, calls it and the pipeline, and publishes.

Parameters: :class:`MappingParameters` (``local_predictor`` and ``detector`` name entries of
:data:`~amslam_mapping.local_predictor.LOCAL_PREDICTORS` and
:data:`~amslam_mapping.detector.DETECTORS`). The oracles read ground truth; sim_node must then
run with ``publish_ground_truth:=true``, and only then does this node subscribe to /sim/gt/*.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger

from amslam_common.conversions import ImageFormatError, from_image_msg
from amslam_common.map_frame import WorldPose
from amslam_common.params import declare_parameters, param
from amslam_common.qos import LATCHED_QOS, STEP_QOS, latched_history
from amslam_common.services import service_handler, topic_handler
from amslam_common.spin import spin_node
from amslam_common.stage_timer import StageTimer
from amslam_common.stamps import header_ns
from amslam_mapping.detector import DETECTORS
from amslam_mapping.frame_sync import NO_START, TABLES_KEPT, FrameSync, ReleasedFrame
from amslam_mapping.local_predictor import LOCAL_PREDICTORS
from amslam_mapping.map_messages import (
    explored_to_msg,
    occupancy_to_msg,
    semantic_map_to_msg,
    store_to_msg,
)
from amslam_mapping.neural_slam import MapAgreement
from amslam_mapping.observations import CameraFrame
from amslam_mapping.occupancy import observed_cells, occupancy_grid
from amslam_mapping.pipeline import MappingPipeline
from amslam_msgs.msg import (
    AgentState,
    ExplorationCommand,
    ExploredArea,
    InstanceTable,
    SemanticMap,
    SmallObjectObservations,
)

RESET_SERVICE = '/amslam/mapping/reset'
RGB_STREAMS = ('rgb', 'state')
GROUND_TRUTH_STREAMS = ('depth', 'ids')
# The latched table is published once per step: a deeper reader history keeps every step's
# (a depth-1 reader keeps only the newest when several arrive between two callbacks).
TABLE_QOS = latched_history(TABLES_KEPT)


@dataclass(frozen=True)
class MappingParameters:
    """mapping_node's parameters."""

    local_predictor: str = param('oracle', 'the local-map predictor (registry LOCAL_PREDICTORS)',
                                 choices=LOCAL_PREDICTORS.names)
    local_predictor_checkpoint: str = param(
        '', "the neural predictor's checkpoint file ('': the shipped one)")
    detector: str = param('oracle', 'the instance detector (registry DETECTORS)',
                          choices=DETECTORS.names)
    detector_checkpoint: str = param(
        '', "the learned detector's checkpoint file ('': the shipped one)")
    detector_sighting_query: float = param(
        0.0, 'learned detector: also a type-query sighting of each object type whose segmenter '
        'probability reaches this (uncalibrated; stands in for a type until an instance of it '
        'reaches small_object_tau; 0: instances only)', low=0.0, high=1.0)
    small_object_tau: float = param(0.8, 'confidence a small-object mask needs to be stored',
                                    low=0.0, high=1.0)
    map_agreement_navigable: float = param(
        0.0, 'the agreement rule (amslam_mapping.neural_slam): a cell keeps its max-pooled '
        'navigable confidence only where the mean of the patches that covered it reaches this, '
        "else it takes that mean (0: the paper's max-pooling)", low=0.0, high=1.0)
    map_agreement_objects: float = param(
        0.0, 'the agreement rule for the 20 large-type channels (0: max-pooling)',
        low=0.0, high=1.0)
    oracle_fill_blind_rows: int = param(
        1, 'ORACLE predictor: rows right ahead of the agent, below the view at the zigzag\'s '
        'horizons, that take the navigability of the row beyond where nothing was seen (0: '
        'strictly what the pixels show)', low=0, high=8)
    timing_log_every: int = param(0, 'log the mean time per frame of each stage every N frames '
                                  '(0: off)', low=0, read_only=False)


class MappingNode(Node):
    """Frames in, semantic map / occupancy / explored area / sightings out."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('mapping_node', **node_kwargs)
        self.params = declare_parameters(self, MappingParameters, on_change=self._on_params)
        self.timer = StageTimer('frame')
        self.ages = StageTimer('frame')
        self.predictor = LOCAL_PREDICTORS.create(self.params.local_predictor, self.params)
        self.detector = DETECTORS.create(self.params.detector, self.params)
        self.ground_truth = self.predictor.needs_ground_truth or self.detector.needs_ground_truth
        agreement = MapAgreement(self.params.map_agreement_navigable,
                                 self.params.map_agreement_objects)
        self.pipeline = MappingPipeline(self.predictor, self.detector,
                                        tau=self.params.small_object_tau, agreement=agreement)
        streams = RGB_STREAMS + (GROUND_TRUTH_STREAMS if self.ground_truth else ())
        self.sync = FrameSync(streams, needs_tables=self.ground_truth)
        self._warned: set[str] = set()
        self._arrived: dict[str, int] = {}
        self._make_publishers()
        self._make_subscriptions()
        self.create_service(Trigger, RESET_SERVICE, self._on_reset)
        self.get_logger().info(
            f'mapping_node ready: local_predictor={self.params.local_predictor} '
            f'({LOCAL_PREDICTORS.note(self.params.local_predictor)}), detector='
            f'{self.params.detector} ({DETECTORS.note(self.params.detector)}), '
            f'tau={self.params.small_object_tau}'
            + (f', map agreement {agreement}' if agreement.active else ''))

    def _on_params(self, params: MappingParameters) -> None:
        self.params = params

    # -- set-up ---------------------------------------------------------------------------------
    def _make_publishers(self) -> None:
        self.pub_map = self.create_publisher(SemanticMap, '/amslam/semantic_map', LATCHED_QOS)
        self.pub_grid = self.create_publisher(OccupancyGrid, '/map', LATCHED_QOS)
        self.pub_explored = self.create_publisher(ExploredArea, '/amslam/explored_area',
                                                  LATCHED_QOS)
        self.pub_objects = self.create_publisher(SmallObjectObservations,
                                                 '/amslam/small_objects', LATCHED_QOS)

    def _make_subscriptions(self) -> None:
        images = [('rgb', '/camera/image_raw')]
        if self.ground_truth:  # ORACLE parts only: a learned variant reads no ground truth
            images += [('depth', '/sim/gt/depth'), ('ids', '/sim/gt/instance_ids')]
            self.create_subscription(InstanceTable, '/sim/gt/instance_table', self._on_table,
                                     TABLE_QOS)
        for stream, topic in images:
            self.create_subscription(Image, topic, self._collector(stream), STEP_QOS)
        self.create_subscription(AgentState, '/amslam/agent_state', self._collector('state'),
                                 STEP_QOS)
        self.create_subscription(ExplorationCommand, '/amslam/exploration/cmd', self._on_command,
                                 STEP_QOS)

    # -- callbacks ------------------------------------------------------------------------------
    def _age_s(self, stamp_ns: int) -> float:
        """Seconds since a step's stamp (sim_node stamps a step when it starts rendering)."""
        return (self.get_clock().now().nanoseconds - stamp_ns) * 1e-9

    def _collector(self, stream: str) -> Any:
        return lambda msg: self._on_stream(stream, msg)

    @topic_handler
    def _on_stream(self, stream: str, msg: Any) -> None:
        self._arrived[stream] = self._arrived.get(stream, 0) + 1
        if self.params.timing_log_every > 0:
            self.ages.add(f'{stream} arrived', self._age_s(header_ns(msg)))
        if self.ground_truth and stream == 'state' and self._arrived['state'] >= 2 and not (
                self._arrived.get('depth') and self._arrived.get('ids')):
            self._warn_once('no-gt', 'agent states arrive but no /sim/gt/depth or '
                            '/sim/gt/instance_ids: the ORACLE predictor needs sim_node '
                            'with publish_ground_truth:=true; no map is made until then')
        for stamp in self.sync.add(stream, header_ns(msg), msg):
            self._warn_once('dropped', f'frame {stamp} never became complete (got only '
                            f'some of {", ".join(self.sync.streams)}); is sim_node running '
                            'with publish_ground_truth:=true? Skipping such frames.')
        self._drain()

    @topic_handler
    def _on_table(self, msg: InstanceTable) -> None:
        n = len(msg.ids)
        if len(msg.object_ids) != n or len(msg.object_types) != n:
            self.get_logger().error(f'instance table with {n} ids, {len(msg.object_ids)} '
                                    f'objectIds and {len(msg.object_types)} types: ignored')
            return
        table = {int(i): (oid, otype) for i, oid, otype in
                 zip(msg.ids, msg.object_ids, msg.object_types, strict=True)}
        self.sync.add_table(header_ns(msg), table)
        self._drain()

    @topic_handler
    def _on_command(self, msg: ExplorationCommand) -> None:
        self.sync.add_command(int(msg.seq), msg.action, bool(msg.injected))
        self._drain()

    @service_handler
    def _on_reset(self, _: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.pipeline.reset()
        self.sync.reset()
        response.success = True
        response.message = 'map cleared; the next agent state with step_count 0 starts the map'
        self.get_logger().info(response.message)
        return response

    # -- per frame ------------------------------------------------------------------------------
    def _drain(self) -> None:
        """Map the frames the synchronisation releases, in order."""
        for frame in self.sync.release():
            try:
                self._process(frame)
            except (ImageFormatError, ValueError) as err:
                self.get_logger().error(f'frame {frame.stamp} skipped: {err}')

    def _process(self, released: ReleasedFrame) -> None:
        if released.new_episode:
            self._begin_episode(released)
        if released.skip == NO_START:
            self._warn_once(released.skip, released.skip)
            return
        if released.skip:
            self.get_logger().error(f'frame {released.stamp} skipped: {released.skip}')
            return
        timer = self.timer
        with timer('table'):
            if released.table_changed and released.table is not None:
                self.predictor.set_id_table(released.table)
                self.detector.set_id_table(released.table)
        state: AgentState = released.items['state']
        with timer('decode'):
            frame = self._frame(released, state)
        pose = released.pose
        assert pose is not None  # set on every frame that is not skipped
        world = WorldPose(float(state.x), float(state.y), int(state.rotation))
        with timer('observe'):
            self.pipeline.observe(frame, pose, world, step=int(state.step_count))
        with timer('explored'):
            if released.marks_explored:
                self.pipeline.mark_explored(pose)
            else:
                self.pipeline.explored.set_pose(pose)
        self._publish(state.header.stamp)
        timer.count()
        self.ages.add('at publication', self._age_s(released.stamp))
        self.ages.count()
        every = self.params.timing_log_every
        if every > 0 and timer.units >= every:
            self.get_logger().info(f'timing {timer.report()}; age of the step (since its stamp) '
                                   f'{self.ages.report(total=False)}')

    def _begin_episode(self, released: ReleasedFrame) -> None:
        if released.unannounced:
            self.get_logger().warning('a new episode started without /amslam/mapping/reset: '
                                      'starting a new map')
        self.pipeline.reset()
        start = self.sync.episode.start
        self.get_logger().info(f'map started at world pose {tuple(start) if start else None}')

    def _frame(self, released: ReleasedFrame, state: AgentState) -> CameraFrame:
        items = released.items
        rgb = from_image_msg(items['rgb'], 'rgb8')
        if not self.ground_truth:
            return CameraFrame(int(state.horizon), rgb)
        depth = from_image_msg(items['depth'], '32FC1')
        ids = from_image_msg(items['ids'], '32SC1')
        if not rgb.shape[:2] == depth.shape == ids.shape:
            raise ValueError(f'image sizes differ: rgb {rgb.shape[:2]}, depth {depth.shape}, '
                             f'ids {ids.shape}')
        return CameraFrame(int(state.horizon), rgb, depth, ids)

    def _publish(self, stamp: Any) -> None:
        """What exploration waits for first (the map, the explored area), then the sightings,
        then the OccupancyGrid ``/map`` for viewers: off the step's critical path, and only
        computed while someone subscribes to it (a viewer that joins gets the next step's)."""
        timer = self.timer
        with timer('preview'):
            current = self.pipeline.current_map()
        explored = self.pipeline.explored
        with timer('publish map'):
            self.pub_map.publish(semantic_map_to_msg(current.confidences, stamp))
        with timer('publish explored, sightings'):
            self.pub_explored.publish(explored_to_msg(explored, stamp))
            self.pub_objects.publish(store_to_msg(self.pipeline.store, stamp))
        if self.pub_grid.get_subscription_count() > 0:
            with timer('publish grid'):
                grid = occupancy_grid(current.navigable(),
                                      observed_cells(current.confidences,
                                                     explored.allocentric(False)))
                self.pub_grid.publish(occupancy_to_msg(grid, stamp))

    def _warn_once(self, key: str, message: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(message)


def main(args: list[str] | None = None) -> None:
    spin_node(MappingNode, args)


if __name__ == '__main__':
    main()
