"""The mapping products as ROS messages and back (no rclpy; only the message packages).

- ``/amslam/semantic_map`` (amslam_msgs/SemanticMap): confidences ``[21, G, G]`` row-major,
  map order (row 0 = the top, the start pose faces up), class names = MAP_CHANNELS.
- ``/map`` (nav_msgs/OccupancyGrid): see :mod:`amslam_mapping.occupancy` (rows bottom-up).
- ``/amslam/explored_area`` (amslam_msgs/ExploredArea): the allocentric area ``[G, G]`` in map
  order (0 / 1, 2 at the agent) and the agent's map pose.
- ``/amslam/small_objects`` (amslam_msgs/SmallObjectObservations): the store's best sighting
  per detected type.

Every grid message carries the same ``info`` (MapMetaData: 0.25 m cells, G x G, the origin of
:func:`amslam_mapping.occupancy.grid_origin_m`) and ``header.frame_id`` ``map``.
"""

from __future__ import annotations

import array
from typing import Any

import numpy as np

from amslam_common.map_frame import CELL_SIZE_M, GRID_SIZE, MapPose, normalize_rotation
from amslam_common.vocabulary import MAP_CHANNELS

from .explored_area import ExploredArea
from .neural_slam import SemanticMap
from .occupancy import grid_origin_m, to_grid_rows
from .small_objects import DEFAULT_TAU, ObjectObservation, SmallObjectStore

MAP_FRAME_ID = 'map'


class MapMessageError(ValueError):
    """A mapping message that does not have the expected classes, size or contents."""


def _header(msg: Any, stamp: Any) -> None:
    msg.header.stamp = stamp
    msg.header.frame_id = MAP_FRAME_ID


def map_info(size: int = GRID_SIZE, stamp: Any = None) -> Any:
    """nav_msgs/MapMetaData of the G x G map grid."""
    from nav_msgs.msg import MapMetaData

    info = MapMetaData()
    if stamp is not None:
        info.map_load_time = stamp
    info.resolution = float(CELL_SIZE_M)
    info.width = info.height = int(size)
    info.origin.position.x, info.origin.position.y = grid_origin_m(size)
    info.origin.orientation.w = 1.0
    return info


def semantic_map_to_msg(confidences: np.ndarray, stamp: Any) -> Any:
    """amslam_msgs/SemanticMap of confidences ``float32 [21, G, G]``."""
    from amslam_msgs.msg import SemanticMap as SemanticMapMsg

    conf = np.ascontiguousarray(confidences, dtype=np.float32)
    msg = SemanticMapMsg()
    _header(msg, stamp)
    msg.info = map_info(conf.shape[1], stamp)
    msg.class_names = list(MAP_CHANNELS)
    values = array.array('f')
    values.frombytes(conf.tobytes())
    msg.confidences = values
    return msg


def semantic_map_from_msg(msg: Any) -> SemanticMap:
    """The SemanticMap a message holds; :class:`MapMessageError` if it is malformed."""
    if list(msg.class_names) != list(MAP_CHANNELS):
        raise MapMessageError(f'semantic map classes {list(msg.class_names)[:3]}... are not '
                              f'the {len(MAP_CHANNELS)} map channels')
    h, w = int(msg.info.height), int(msg.info.width)
    conf = np.frombuffer(msg.confidences, dtype=np.float32) if isinstance(
        msg.confidences, array.array) else np.asarray(msg.confidences, dtype=np.float32)
    if h != w or conf.size != len(MAP_CHANNELS) * h * w:
        raise MapMessageError(f'semantic map of {conf.size} values is not {len(MAP_CHANNELS)}'
                              f' x {h} x {w} (square)')
    try:
        return SemanticMap.from_confidences(conf.reshape(len(MAP_CHANNELS), h, w))
    except ValueError as err:
        raise MapMessageError(str(err)) from err


def occupancy_to_msg(grid: np.ndarray, stamp: Any) -> Any:
    """nav_msgs/OccupancyGrid of an ``int8 [G, G]`` occupancy grid in map order."""
    from nav_msgs.msg import OccupancyGrid

    msg = OccupancyGrid()
    _header(msg, stamp)
    msg.info = map_info(grid.shape[0], stamp)
    values = array.array('b')
    values.frombytes(to_grid_rows(grid.astype(np.int8)).tobytes())
    msg.data = values
    return msg


def explored_to_msg(area: ExploredArea, stamp: Any) -> Any:
    """amslam_msgs/ExploredArea of an explored area (allocentric, agent marked 2)."""
    from amslam_msgs.msg import ExploredArea as ExploredAreaMsg

    msg = ExploredAreaMsg()
    _header(msg, stamp)
    msg.info = map_info(area.size, stamp)
    cells = area.allocentric(mark_agent=True)
    values = array.array('B')
    values.frombytes(np.clip(cells, 0, 255).astype(np.uint8).tobytes())
    msg.cells = values
    if area.pose is not None:
        msg.agent_row, msg.agent_col, msg.agent_rotation = (int(v) for v in area.pose)
    return msg


def explored_from_msg(msg: Any) -> tuple[ExploredArea, MapPose]:
    """The explored area and the agent's map pose of a message."""
    h, w = int(msg.info.height), int(msg.info.width)
    cells = np.frombuffer(bytes(msg.cells), dtype=np.uint8)
    if h != w or cells.size != h * w:
        raise MapMessageError(f'explored area of {cells.size} cells is not {h} x {w} (square)')
    try:
        pose = MapPose(int(msg.agent_row), int(msg.agent_col),
                       normalize_rotation(msg.agent_rotation))
    except ValueError as err:
        raise MapMessageError(str(err)) from err
    return ExploredArea.from_allocentric(cells.reshape(h, w), pose), pose


def store_to_msg(store: SmallObjectStore, stamp: Any) -> Any:
    """amslam_msgs/SmallObjectObservations of the store's best sightings."""
    from amslam_msgs.msg import SmallObjectObservation, SmallObjectObservations

    msg = SmallObjectObservations()
    msg.header.stamp = stamp
    msg.header.frame_id = MAP_FRAME_ID
    for obs in store.observations():
        row, col, rot = obs.map_pose
        msg.observations.append(SmallObjectObservation(
            object_type=obs.object_type, row=int(row), col=int(col), rotation=int(rot),
            horizon=int(obs.horizon_deg), mask_area=int(obs.area),
            confidence=float(obs.confidence)))
    return msg


def store_from_msg(msg: Any, tau: float = DEFAULT_TAU) -> SmallObjectStore:
    """A SmallObjectStore holding a message's sightings."""
    store = SmallObjectStore(tau)
    try:
        store.restore(ObjectObservation(
            o.object_type, MapPose(int(o.row), int(o.col), normalize_rotation(o.rotation)),
            int(o.horizon), int(o.mask_area), float(o.confidence)) for o in msg.observations)
    except ValueError as err:
        raise MapMessageError(str(err)) from err
    return store
