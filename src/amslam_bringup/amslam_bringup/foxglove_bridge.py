"""foxglove_bridge: the live graph in Foxglove, over its WebSocket protocol (foxglove-sdk).

    ros2 run amslam_bringup foxglove_bridge [--ros-args -p host:=127.0.0.1 -p port:=8765]

Channels (docs/foxglove.md says which panel shows what):

- ``/camera/image_raw`` (foxglove.RawImage): the camera, converted only while someone watches;
- ``/amslam/semantic_map/image`` (foxglove.CompressedImage, PNG): the semantic map drawn as the
  recorder's map.png (cells, objects, trajectory, numbered waypoints, a legend), at most
  ``max_picture_hz``;
- ``/map``, ``/odom``, ``/amslam/agent_state``, ``/amslam/task`` (ROS 2 CDR, schema ros2msg):
  forwarded as they are, so Foxglove's own ROS decoding applies (Map / 3D / Raw Messages);
- ``/tf`` (foxglove.FrameTransforms): ``map -> odom`` (the episode start), ``odom -> base_link``;
- ``/amslam/trajectory`` and ``/amslam/waypoints`` (foxglove.SceneUpdate): the agent's path and
  the planned waypoints (from ``/amslam/planning/waypoint``, amslam_msgs/Waypoint) in 3D.

A client that subscribes late gets the latest map, picture, transforms and scenes at once (the
protocol has no latching). Malformed messages are logged and skipped; the bridge keeps serving.
Parameters: ``host`` (127.0.0.1: loopback only), ``port`` (8765; 0 = any free port, logged),
``max_picture_hz`` (4.0).
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

import foxglove
from foxglove.channels import (
    CompressedImageChannel,
    FrameTransformsChannel,
    RawImageChannel,
    SceneUpdateChannel,
)
from foxglove.websocket import ChannelView, Client, ServerListener
from nav_msgs.msg import OccupancyGrid, Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image

from amslam_bringup import foxglove_messages as fm
from amslam_bringup import foxglove_views as views
from amslam_common.qos import LATCHED_QOS, STEP_QOS
from amslam_common.spin import spin_node
from amslam_msgs.msg import AgentState, SemanticMap, Task, Waypoint
from amslam_ros2cli.rosbag2.definitions import SCHEMA_ENCODING, message_definition

WAYPOINT_TOPIC = '/amslam/planning/waypoint'
FORWARDED = {'/map': OccupancyGrid, '/odom': Odometry, '/amslam/agent_state': AgentState,
             '/amslam/task': Task}


def ros_channel(topic: str, msg_type: Any, context: foxglove.Context) -> foxglove.Channel:
    """A channel of ROS 2 CDR messages with the type's ros2msg definition as its schema."""
    module = msg_type.__module__.split('.')
    name = f'{module[0]}/{module[1]}/{msg_type.__name__}'
    schema = foxglove.Schema(name=name, encoding=SCHEMA_ENCODING,
                             data=message_definition(name).encode())
    return foxglove.Channel(topic, schema=schema, message_encoding='cdr', context=context)


class BridgeStartError(RuntimeError):
    """The WebSocket server could not start (port in use, bad host)."""


class _Replay(ServerListener):
    """Sends a late subscriber the latest message of a latched-like channel."""

    def __init__(self, bridge: FoxgloveBridge) -> None:
        self.bridge = bridge

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        self.bridge.replay(channel.id)


class FoxgloveBridge(Node):
    """Subscribes to the graph, converts, and logs to a foxglove WebSocket server."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('foxglove_bridge', **node_kwargs)
        host = str(self.declare_parameter('host', '127.0.0.1', ParameterDescriptor(
            description='address the WebSocket server binds (127.0.0.1: this machine only)',
            read_only=True)).value)
        port = int(self.declare_parameter('port', 8765, ParameterDescriptor(
            description='TCP port (0: any free port)', read_only=True)).value)
        self.picture_period_s = 1.0 / max(float(self.declare_parameter(
            'max_picture_hz', 4.0).value), 0.1)
        self.fox = foxglove.Context()
        self.camera = RawImageChannel('/camera/image_raw', context=self.fox)
        self.picture = CompressedImageChannel('/amslam/semantic_map/image', context=self.fox)
        self.tf = FrameTransformsChannel('/tf', context=self.fox)
        self.trajectory = SceneUpdateChannel('/amslam/trajectory', context=self.fox)
        self.waypoints = SceneUpdateChannel('/amslam/waypoints', context=self.fox)
        self.forwarded = {t: ros_channel(t, m, self.fox) for t, m in FORWARDED.items()}
        self._lock = threading.Lock()
        self._latest: dict[int, tuple[Any, Any]] = {}
        self.track = views.EpisodeTrack()
        self._map: Any = None
        self._grid: Any = None
        self._task: Any = None
        self._state: Any = None
        self._odom: tuple[Any, Any] | None = None
        self._dirty = False
        self._last_picture = 0.0
        self._subscribe()
        try:
            self.server = foxglove.start_server(name='amslam', host=host, port=port,
                                                context=self.fox, server_listener=_Replay(self))
        except RuntimeError as error:  # the port is taken, the host is not an address here
            raise BridgeStartError(f'cannot serve on ws://{host}:{port}: {error}') from error
        self.create_timer(0.05, self._refresh)
        self.get_logger().info(f'foxglove_bridge serving on ws://{host}:{self.server.port} '
                               '(Foxglove: Open connection -> Foxglove WebSocket)')

    def _subscribe(self) -> None:
        self.create_subscription(Image, '/camera/image_raw', self._on_image, STEP_QOS)
        self.create_subscription(SemanticMap, '/amslam/semantic_map', self._on_map, LATCHED_QOS)
        self.create_subscription(OccupancyGrid, '/map', self._on_grid, LATCHED_QOS)
        self.create_subscription(Odometry, '/odom', self._on_odom, STEP_QOS)
        self.create_subscription(AgentState, '/amslam/agent_state', self._on_state, STEP_QOS)
        self.create_subscription(Task, '/amslam/task', self._on_task, LATCHED_QOS)
        self.create_subscription(Waypoint, WAYPOINT_TOPIC, self._on_waypoint, LATCHED_QOS)

    # -- logging with a latest-message cache ----------------------------------------------------
    def _log(self, channel: Any, message: Any, keep: bool = True) -> None:
        if keep:
            with self._lock:
                self._latest[channel.id()] = (channel, message)
        channel.log(message)

    def replay(self, channel_id: int) -> None:
        """Log the cached message of a channel again (a client just subscribed to it)."""
        if channel_id == self.picture.id():
            self._dirty = True
        with self._lock:
            cached = self._latest.get(channel_id)
        if cached is not None:
            cached[0].log(cached[1])

    def _forward(self, topic: str, msg: Any, keep: bool) -> None:
        self._log(self.forwarded[topic], serialize_message(msg), keep)

    def _warn(self, what: str, error: Exception) -> None:
        self.get_logger().warning(f'{what} not shown: {error}', throttle_duration_sec=5.0)

    # -- topics ---------------------------------------------------------------------------------
    def _on_image(self, msg: Image) -> None:
        if not self.camera.has_sinks():
            return
        try:
            self.camera.log(fm.camera_message(
                msg.height, msg.width, msg.encoding, msg.step, bytes(msg.data),
                views.stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec),
                msg.header.frame_id or 'camera'))
        except views.ViewError as error:
            self._warn('camera image', error)

    def _on_map(self, msg: SemanticMap) -> None:
        try:
            conf = views.semantic_confidences(list(msg.class_names), msg.info.height,
                                              msg.info.width, msg.confidences)
        except views.ViewError as error:
            self._warn('semantic map', error)
            return
        self._map, self._dirty = (conf, list(msg.class_names)), True

    def _on_grid(self, msg: OccupancyGrid) -> None:
        self._forward('/map', msg, keep=True)
        try:
            self._grid = views.occupancy_in_map_order(msg.info.height, msg.info.width, msg.data)
        except views.ViewError as error:
            self._warn('occupancy grid', error)
            self._grid = None
        self._dirty = True

    def _on_odom(self, msg: Odometry) -> None:
        self._forward('/odom', msg, keep=False)
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        self._odom = ((p.x, p.y), (q.x, q.y, q.z, q.w))
        self._log(self.tf, fm.transforms_message(views.transforms(self.track, *self._odom),
                                                 self._now_ns()))

    def _on_state(self, msg: AgentState) -> None:
        self._forward('/amslam/agent_state', msg, keep=False)
        try:
            new_episode = self.track.add_state(msg.step_count, msg.x, msg.y, msg.rotation)
        except ValueError as error:  # a rotation that is not a multiple of 90
            self._warn('agent state', error)
            return
        self._state, self._dirty = msg, True
        if new_episode:              # map -> odom changed: send it without waiting for /odom
            self._log(self.tf, fm.transforms_message(
                views.transforms(self.track, *(self._odom or (None, None))), self._now_ns()))

    def _on_task(self, msg: Task) -> None:
        self._forward('/amslam/task', msg, keep=True)
        self._task, self._dirty = msg, True

    def _on_waypoint(self, msg: Waypoint) -> None:
        self.track.add_waypoint(msg.row, msg.col, msg.rotation, msg.horizon, msg.source,
                                msg.reason)
        self._dirty = True

    # -- the slower views -----------------------------------------------------------------------
    def _refresh(self) -> None:
        now = time.monotonic()
        if not self._dirty or now - self._last_picture < self.picture_period_s:
            return
        self._dirty, self._last_picture = False, now
        stamp = self._now_ns()
        self._log(self.trajectory, fm.trajectory_scene(self.track, stamp))
        self._log(self.waypoints, fm.waypoint_scene(self.track, stamp))
        if self._map is not None and self.picture.has_sinks():
            conf, names = self._map
            grid = self._grid if self._grid is not None and self._grid.shape == conf.shape[1:] \
                else None
            picture = views.map_picture(conf, names, grid, self.track, self._title())
            self._log(self.picture, fm.picture_message(picture, stamp))

    def _title(self) -> list[str]:
        lines = []
        if self._task is not None:
            lines += [f'{self._task.split}/{self._task.index}  {self._task.task_type}',
                      self._task.goal_text]
        if self._state is not None:
            lines.append(f'step {self._state.step_count}: {self._state.last_action or "-"} '
                         f'({"ok" if self._state.last_action_success else "failed"})')
        return lines

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def destroy_node(self) -> None:
        self.server.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    try:
        spin_node(FoxgloveBridge, args)
    except BridgeStartError as error:
        print(f'[foxglove_bridge] error: {error}', file=sys.stderr, flush=True)
        sys.exit(1)


if __name__ == '__main__':
    main()
