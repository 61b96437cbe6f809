"""What the Foxglove bridge shows, as plain values: the pure part (no rclpy, no foxglove).

Frames (docs/conventions.md): ``odom`` is the simulator's world frame (x east, y north, m);
``base_link`` the agent; ``map`` the episode's map frame, origin at the start cell's centre, x to
the start pose's right, y ahead of it (so map cell ``(row, col)`` is at
``((col - 18) * 0.25, (18 - row) * 0.25)``). ``map -> odom`` comes from the episode's start pose
(the first agent state with step 0), ``odom -> base_link`` from ``/odom``.

- :func:`semantic_confidences` / :func:`occupancy_in_map_order`: checked arrays of the map
  messages (:class:`ViewError` on a malformed one).
- :func:`map_picture`: the semantic map as an RGB picture (the recorder's map.png, live).
- :class:`EpisodeTrack`: the episode's start, trajectory and planned waypoints.
- :func:`transforms`, :func:`trajectory_points`, :func:`agent_marker`, :func:`waypoint_markers`:
  the 3D panel's geometry (:mod:`amslam_bringup.foxglove_messages` makes messages of it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from amslam_bringup.recorder import MapPicture, draw_map
from amslam_common.episode_start import EpisodeStart
from amslam_common.map_frame import (
    CELL_SIZE_M,
    CENTER,
    WorldPose,
    normalize_rotation,
    world_to_map,
)

MAP_FRAME, ODOM_FRAME, BASE_FRAME = 'map', 'odom', 'base_link'


class ViewError(ValueError):
    """A message that cannot be shown (wrong sizes, unknown encoding)."""


def stamp_ns(sec: int, nanosec: int) -> int:
    return int(sec) * 1_000_000_000 + int(nanosec)


def semantic_confidences(class_names: Sequence[str], height: int, width: int,
                         values: Any) -> np.ndarray:
    """``float32 [C, H, W]`` of a SemanticMap's fields (C = len(class_names))."""
    conf = np.asarray(values, dtype=np.float32)
    expected = len(class_names) * int(height) * int(width)
    if not class_names or conf.size != expected:
        raise ViewError(f'semantic map of {conf.size} values is not {len(class_names)} classes '
                        f'x {height} x {width}')
    return conf.reshape(len(class_names), int(height), int(width))


def occupancy_in_map_order(height: int, width: int, data: Any) -> np.ndarray:
    """``int8 [H, W]`` of an OccupancyGrid's data in map order (its rows are stored bottom-up)."""
    cells = np.asarray(data, dtype=np.int8)
    if cells.size != int(height) * int(width):
        raise ViewError(f'occupancy grid of {cells.size} cells is not {height} x {width}')
    return cells.reshape(int(height), int(width))[::-1]


@dataclass
class EpisodeTrack:
    """The current episode as the agent states and planned waypoints tell it."""

    episode: EpisodeStart = field(default_factory=EpisodeStart)
    world: list[WorldPose] = field(default_factory=list)
    waypoints: list[dict[str, Any]] = field(default_factory=list)

    def add_state(self, step_count: int, x: float, y: float, rotation_deg: int) -> bool:
        """Feed one agent state; True when it starts a new episode (the track restarts).

        ValueError (and nothing changes) when the rotation is not a multiple of 90 degrees.
        """
        pose = WorldPose(float(x), float(y), normalize_rotation(rotation_deg))
        new = self.episode.update(int(step_count), pose)
        if new:
            self.world.clear()
            self.waypoints.clear()
        if self.episode.start is not None:
            self.world.append(pose)
        return new

    def add_waypoint(self, row: int, col: int, rotation: int, horizon: int = -1000,
                     source: str = '', reason: str = '') -> None:
        self.waypoints.append({'row': int(row), 'col': int(col), 'rotation': int(rotation),
                               'horizon': int(horizon), 'source': source, 'reason': reason})

    @property
    def start(self) -> WorldPose | None:
        return self.episode.start

    def map_poses(self) -> list[tuple[int, int, int]]:
        """The trajectory in map cells ``(row, col, rot)``, start first."""
        if self.start is None:
            return []
        return [tuple(world_to_map(p, self.start)) for p in self.world]  # type: ignore[misc]


def map_picture(confidences: np.ndarray, class_names: Sequence[str],
                occupancy: np.ndarray | None, track: EpisodeTrack,
                title: Sequence[str] = ()) -> np.ndarray:
    """``uint8 [H, W, 3]`` RGB picture of the map with the trajectory and the waypoints."""
    picture = draw_map(MapPicture(confidences, list(class_names), track.map_poses(),
                                  list(track.waypoints), occupancy, list(title)))
    return cv2.cvtColor(picture, cv2.COLOR_BGR2RGB)


def cell_centre_m(row: int, col: int) -> tuple[float, float]:
    """``(x, y)`` metres in frame ``map`` of the centre of map cell ``(row, col)``."""
    return (col - CENTER) * CELL_SIZE_M, (CENTER - row) * CELL_SIZE_M


def yaw_quaternion(yaw_rad: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation about +z."""
    return 0.0, 0.0, math.sin(yaw_rad / 2), math.cos(yaw_rad / 2)


def world_yaw(rotation_deg: float) -> float:
    """REP-103 yaw (rad, ccw from +x = east) of a clockwise-from-north rotation."""
    return math.radians(90.0 - rotation_deg)


def map_yaw(rot_deg: float) -> float:
    """Yaw (rad, ccw from the map's +x) of a map rotation (clockwise from up)."""
    return math.radians(90.0 - rot_deg)


def map_to_odom(start: WorldPose) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of frame ``odom`` in frame ``map`` (the inverse of the start pose)."""
    x0, y0 = (round(v / CELL_SIZE_M) * CELL_SIZE_M for v in start[:2])
    theta = math.radians(start[2])                  # map -> odom rotates by +r0
    c, s = math.cos(theta), math.sin(theta)
    return -(c * x0 - s * y0), -(s * x0 + c * y0), theta


@dataclass(frozen=True)
class Transform:
    """One frame in its parent: translation (m) and rotation as a quaternion (x, y, z, w)."""

    parent: str
    child: str
    x: float
    y: float
    quaternion: tuple[float, float, float, float]


@dataclass(frozen=True)
class Marker:
    """A pose to draw (frame, metres, yaw in rad) with its label."""

    frame: str
    x: float
    y: float
    yaw: float
    label: str = ''


def transforms(track: EpisodeTrack, odom_xy: tuple[float, float] | None,
               odom_quaternion: tuple[float, float, float, float] | None) -> list[Transform]:
    """``map -> odom`` (once the episode has a start) and ``odom -> base_link`` (with odometry)."""
    found = []
    if track.start is not None:
        x, y, yaw = map_to_odom(track.start)
        q = yaw_quaternion(yaw)
        found.append(Transform(MAP_FRAME, ODOM_FRAME, x, y, q))
    if odom_xy is not None and odom_quaternion is not None:
        found.append(Transform(ODOM_FRAME, BASE_FRAME, odom_xy[0], odom_xy[1], odom_quaternion))
    return found


def trajectory_points(track: EpisodeTrack) -> list[tuple[float, float]]:
    """The agent's path in frame ``odom`` (metres), start first."""
    return [(p.x, p.y) for p in track.world]


def agent_marker(track: EpisodeTrack) -> Marker | None:
    """The agent's last pose (frame ``odom``)."""
    if not track.world:
        return None
    last = track.world[-1]
    return Marker(ODOM_FRAME, last.x, last.y, world_yaw(last.rotation_deg))


def waypoint_markers(track: EpisodeTrack) -> list[Marker]:
    """One marker per planned waypoint (frame ``map``), labelled 'k source'."""
    markers = []
    for k, wp in enumerate(track.waypoints, 1):
        x, y = cell_centre_m(wp['row'], wp['col'])
        label = f"{k} {wp.get('source', '')}".strip()
        markers.append(Marker(MAP_FRAME, x, y, map_yaw(wp['rotation']), label))
    return markers
