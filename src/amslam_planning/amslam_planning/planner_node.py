"""planner_node: ``/amslam/plan_to_object`` over the latest semantic map and sightings.

Subscribes to ``/amslam/semantic_map`` and ``/amslam/small_objects`` (latched) and to
``/amslam/agent_state``, whose poses give the cells the agent has stood on this episode (the
planner adds them to the post-processed navigable area, see amslam_planning.online_planner).

The map and the sightings come as serialized messages (raw subscriptions) and are decoded only
when a plan needs them (:mod:`amslam_common.lazy_topic`): during an exploration they arrive every
step and are read a few times per episode.

Publishes each planned waypoint on ``/amslam/planning/waypoint`` (latched, for viewers).

Service ``/amslam/plan_to_object`` (PlanToObject): the waypoint of ``target`` (container
fallback) and the Dijkstra actions from the start pose, avoiding the request's blocked MoveAhead
transitions ``(blocked_rows[k], blocked_cols[k], blocked_rotations[k])``, planned on a map at
least as new as the request's ``map_stamp`` (the caller's latest step; the planner waits up to
``map_wait_s`` for it). Otherwise ``success=false`` with ``error_code``:

- BAD_REQUEST: empty target, start cell off the map, start rotation not a multiple of 90, or
  blocked lists of different lengths;
- MAP_TIMEOUT: no map of ``map_stamp`` or later within ``map_wait_s``;
- UNKNOWN_CLASS: the target (or container) is not an object class;
- NOT_OBSERVED: no evidence of the target or its container;
- NO_PATH: evidence, but no reachable place to stand;
- START_BLOCKED: no path because the start pose is boxed in on the map;
- INTERNAL: an unexpected exception (a bug; the traceback is in the node's log).

The codes are the constants of ``amslam_msgs/srv/PlanToObject``. Parameters:
:class:`PlannerParameters`.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Any

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node

from amslam_common.episode_start import EpisodeStart
from amslam_common.lazy_topic import LatestSerialized, rclpy_decoder
from amslam_common.lean_executor import defer
from amslam_common.map_frame import GRID_SIZE, MapPose, WorldPose, normalize_rotation
from amslam_common.params import declare_parameters, param
from amslam_common.qos import LATCHED_QOS, STEP_QOS
from amslam_common.services import service_handler, topic_handler
from amslam_common.spin import spin_node
from amslam_common.stamps import header_ns, stamp_ns
from amslam_mapping.map_messages import semantic_map_from_msg, store_from_msg
from amslam_mapping.neural_slam import SemanticMap
from amslam_mapping.small_objects import SmallObjectStore
from amslam_msgs.msg import AgentState, SmallObjectObservations
from amslam_msgs.msg import SemanticMap as SemanticMapMsg
from amslam_msgs.msg import Waypoint as WaypointMsg
from amslam_msgs.srv import PlanToObject
from amslam_planning.errors import NoPathError, NotObservedError, UnknownClassError
from amslam_planning.online_planner import OnlinePlanner, free_cells, start_boxed_in
from amslam_planning.waypoints import Waypoint, WaypointConfig, WaypointGenerator

SERVICE = '/amslam/plan_to_object'
WAYPOINT_TOPIC = '/amslam/planning/waypoint'
NO_CONTAINER = ('', 'None', 'none')
Codes = PlanToObject.Response


@dataclass(frozen=True)
class PlannerParameters:
    """planner_node's parameters: the paper's Table 4 switches (all on) and the map wait."""

    use_object_map_waypoints: bool = param(True, 'waypoints from the object map (Table 4)')
    use_instance_mask_waypoints: bool = param(True, 'waypoints from small-object instance masks '
                                              '(Table 4)')
    use_backup_steps: bool = param(True, 'back-up steps 3 / 2 / 1 from the object (Table 4)')
    map_wait_s: float = param(2.0, 'seconds to wait for a map as new as the request\'s '
                              'map_stamp', low=0.0, read_only=False)


class PlanRequestError(ValueError):
    """A request the planner refuses, with its error code."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code


class PlannerNode(Node):
    """Waypoints + Dijkstra for navigation subgoals, as a service."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__('planner_node', **node_kwargs)
        self.params = declare_parameters(self, PlannerParameters, on_change=self._on_params)
        p = self.params
        self.config = WaypointConfig(use_object_map=p.use_object_map_waypoints,
                                     use_instance_masks=p.use_instance_mask_waypoints,
                                     use_backup=p.use_backup_steps)
        self._lock = threading.Condition()
        log = self.get_logger()
        self._maps: LatestSerialized[tuple[int, SemanticMap]] = LatestSerialized(
            rclpy_decoder(SemanticMapMsg, _keyed_map),
            lambda err: log.error(f'semantic map ignored: {err}'))
        # the sightings are published after the map of the same step
        self._stores: LatestSerialized[tuple[int, SmallObjectStore]] = LatestSerialized(
            rclpy_decoder(SmallObjectObservations, _keyed_store),
            lambda err: log.error(f'small-object sightings ignored: {err}'))
        self._episode = EpisodeStart()
        self._visited: set[tuple[int, int]] = set()
        self._state_key = -1
        topics = MutuallyExclusiveCallbackGroup()
        # read in batches between plan requests (the exploration phase sends no requests)
        defer(self.create_subscription(SemanticMapMsg, '/amslam/semantic_map', self._on_map,
                                       LATCHED_QOS, callback_group=topics, raw=True))
        defer(self.create_subscription(SmallObjectObservations, '/amslam/small_objects',
                                       self._on_objects, LATCHED_QOS, callback_group=topics,
                                       raw=True))
        defer(self.create_subscription(AgentState, '/amslam/agent_state', self._on_state,
                                       STEP_QOS, callback_group=topics))
        self.create_service(PlanToObject, SERVICE, self._on_plan,
                            callback_group=MutuallyExclusiveCallbackGroup())
        # the last planned waypoint, latched, for viewers (Foxglove, ros2 topic echo)
        self.pub_waypoint = self.create_publisher(WaypointMsg, WAYPOINT_TOPIC, LATCHED_QOS)
        c = self.config
        self.get_logger().info(
            f'planner_node ready: object-map waypoints {c.use_object_map}, instance-mask '
            f'waypoints {c.use_instance_masks}, back-up steps {c.use_backup}')

    def _on_params(self, params: PlannerParameters) -> None:
        self.params = params

    # -- topics ---------------------------------------------------------------------------------
    @topic_handler
    def _on_map(self, data: bytes) -> None:
        with self._lock:
            self._maps.put(data)
            self._lock.notify_all()

    @topic_handler
    def _on_objects(self, data: bytes) -> None:
        with self._lock:
            self._stores.put(data)
            self._lock.notify_all()

    @topic_handler
    def _on_state(self, msg: AgentState) -> None:
        world = WorldPose(float(msg.x), float(msg.y), int(msg.rotation))
        with self._lock:
            if self._episode.update(int(msg.step_count), world):
                self._visited.clear()
            if self._episode.start is not None:
                pose = self._episode.to_map(world)
                self._visited.add((pose.row, pose.col))
            self._state_key = max(self._state_key, header_ns(msg))

    # -- service --------------------------------------------------------------------------------
    @service_handler
    def _on_plan(self, request: PlanToObject.Request,
                 response: PlanToObject.Response) -> PlanToObject.Response:
        try:
            self._plan(request, response)
        except PlanRequestError as err:
            response.success, response.error_code, response.message = False, err.code, str(err)
        if not response.success:
            self.get_logger().info(f'plan to {request.target!r}: {response.error_code}: '
                                   f'{response.message}')
        return response

    def _plan(self, request: PlanToObject.Request, response: PlanToObject.Response) -> None:
        target = request.target.strip()
        if not target:
            raise PlanRequestError(Codes.BAD_REQUEST, 'empty target')
        container = None if request.container.strip() in NO_CONTAINER else (
            request.container.strip())
        start = self._start_pose(request)
        blocked = blocked_transitions(request)
        semantic_map, store, visited = self._snapshot(
            stamp_ns(request.map_stamp))
        planner = OnlinePlanner(WaypointGenerator(semantic_map, store, self.config))
        try:
            plan = planner.plan(target, container, start, visited=visited, blocked=blocked)
        except UnknownClassError as err:
            raise PlanRequestError(Codes.UNKNOWN_CLASS, str(err)) from err
        except NotObservedError as err:
            raise PlanRequestError(Codes.NOT_OBSERVED, str(err)) from err
        except NoPathError as err:
            if start_boxed_in(free_cells(semantic_map.navigable(), visited), start, blocked):
                raise PlanRequestError(Codes.START_BLOCKED, f'the start pose {tuple(start)} is '
                                       f'boxed in on the map ({err})') from err
            raise PlanRequestError(Codes.NO_PATH, str(err)) from err
        response.success, response.error_code = True, ''
        response.waypoint = waypoint_msg(plan.waypoint)
        self.pub_waypoint.publish(response.waypoint)
        response.actions = list(plan.actions)
        response.message = (f'{len(plan.actions)} actions to {tuple(plan.waypoint.pose)}: '
                            f'{plan.waypoint.reason}'
                            + (f' ({len(blocked)} blocked move(s) avoided)' if blocked else ''))

    @staticmethod
    def _start_pose(request: PlanToObject.Request) -> MapPose:
        row, col = int(request.start_row), int(request.start_col)
        try:
            rot = normalize_rotation(request.start_rotation)
        except ValueError as err:
            raise PlanRequestError(Codes.BAD_REQUEST, f'start rotation: {err}') from err
        if not (0 <= row < GRID_SIZE and 0 <= col < GRID_SIZE):
            raise PlanRequestError(Codes.BAD_REQUEST, f'start cell ({row}, {col}) is off the '
                                   f'{GRID_SIZE} x {GRID_SIZE} map')
        return MapPose(row, col, rot)

    def _snapshot(self, min_key: int
                  ) -> tuple[SemanticMap, SmallObjectStore, set[tuple[int, int]]]:
        """The map of stamp ``min_key`` or later (waiting up to map_wait_s; MAP_TIMEOUT), the
        sightings of that step or later (those known by then if they are late), and the cells
        visited up to that step (those known by then)."""
        wait_s = self.params.map_wait_s
        deadline = time.monotonic() + wait_s
        with self._lock:
            while True:
                keyed_map, keyed_store = self._maps.latest(), self._stores.latest()
                map_key = -1 if keyed_map is None else keyed_map[0]
                store_key = -1 if keyed_store is None else keyed_store[0]
                if min(map_key, store_key, self._state_key) >= min_key:
                    break
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                self._lock.wait(remaining)
            if keyed_map is None or map_key < min_key:
                have = 'no map' if keyed_map is None else f'the latest map is {map_key} ns'
                raise PlanRequestError(Codes.MAP_TIMEOUT, f'no semantic map of stamp {min_key} ns '
                                       f'or later within {wait_s:.1f} s ({have}; is '
                                       'mapping_node running?)')
            store = SmallObjectStore() if keyed_store is None else keyed_store[1]
            return keyed_map[1], store, set(self._visited)


def _keyed_map(msg: Any) -> tuple[int, SemanticMap]:
    return header_ns(msg), semantic_map_from_msg(msg)


def _keyed_store(msg: Any) -> tuple[int, SmallObjectStore]:
    return header_ns(msg), store_from_msg(msg)


def blocked_transitions(request: PlanToObject.Request) -> set[tuple[int, int, int]]:
    """The request's blocked MoveAhead states ``(row, col, rot)``; BAD_REQUEST when the three
    lists differ in length or a rotation is not a multiple of 90."""
    rows, cols, rots = (list(request.blocked_rows), list(request.blocked_cols),
                        list(request.blocked_rotations))
    if not len(rows) == len(cols) == len(rots):
        raise PlanRequestError(Codes.BAD_REQUEST, f'blocked_rows/cols/rotations have lengths '
                               f'{len(rows)}/{len(cols)}/{len(rots)}')
    try:
        return {(int(r), int(c), normalize_rotation(int(rot)))
                for r, c, rot in zip(rows, cols, rots, strict=True)}
    except ValueError as err:
        raise PlanRequestError(Codes.BAD_REQUEST, f'blocked rotation: {err}') from err


def waypoint_msg(wp: Waypoint) -> WaypointMsg:
    """The PlanToObject waypoint of a core Waypoint (source ``container`` when it stands in).

    The horizon stays HORIZON_UNKNOWN: the horizon search decides it on arrival (a sighting's
    horizon is mentioned in the reason).
    """
    source = 'container' if wp.via_container else wp.source
    return WaypointMsg(row=int(wp.row), col=int(wp.col), rotation=int(wp.rot),
                       horizon=WaypointMsg.HORIZON_UNKNOWN, source=source, reason=wp.reason)


def main(args: list[str] | None = None) -> None:
    spin_node(PlannerNode, args, threads=2)


if __name__ == '__main__':
    main()
