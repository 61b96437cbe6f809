"""The Foxglove bridge's pure parts: episode track, frames, checked arrays, messages."""

from __future__ import annotations

import math

import numpy as np
import pytest

from amslam_bringup import foxglove_messages as fm
from amslam_bringup import foxglove_views as views
from amslam_common.map_frame import CELL_SIZE_M, WorldPose, world_to_map
from amslam_common.vocabulary import MAP_CHANNELS


def _track() -> views.EpisodeTrack:
    track = views.EpisodeTrack()
    assert track.add_state(0, 1.0, 2.0, 90)                # start: facing east
    track.add_state(1, 1.25, 2.0, 90)                      # one MoveAhead east
    track.add_state(2, 1.25, 2.0, 180)                     # RotateRight: facing south
    track.add_waypoint(15, 18, 0, 30, 'object_map', 'Fridge: most confident')
    return track


def test_track_follows_one_episode_and_restarts_on_the_next() -> None:
    track = _track()
    assert track.map_poses() == [(18, 18, 0), (17, 18, 0), (17, 18, 90)]
    assert not track.add_state(3, 1.25, 1.75, 180)
    assert track.add_state(0, -3.0, 0.5, 0)                # a reset: a new episode
    assert track.map_poses() == [(18, 18, 0)] and track.waypoints == []
    with pytest.raises(ValueError, match='multiple of 90'):
        track.add_state(1, 0.0, 0.0, 45)
    assert len(track.world) == 1


@pytest.mark.parametrize('start', [(1.0, 2.0, 90), (0.0, 0.0, 0), (-2.5, 1.25, 180),
                                   (3.0, -1.0, 270)])
def test_map_to_odom_agrees_with_world_to_map(start: tuple[float, float, int]) -> None:
    x, y, yaw = views.map_to_odom(WorldPose(*start))
    for world in [(start[0] + 0.5, start[1] - 0.75), (start[0] - 1.0, start[1] + 0.25)]:
        row, col, _ = world_to_map(WorldPose(world[0], world[1], start[2]), start)
        mx = x + math.cos(yaw) * world[0] - math.sin(yaw) * world[1]
        my = y + math.sin(yaw) * world[0] + math.cos(yaw) * world[1]
        assert (mx, my) == pytest.approx(views.cell_centre_m(row, col))


def test_transforms_need_a_start_and_odometry() -> None:
    assert views.transforms(views.EpisodeTrack(), None, None) == []
    track = _track()
    (map_odom,) = views.transforms(track, None, None)
    assert (map_odom.parent, map_odom.child) == ('map', 'odom')
    found = views.transforms(track, (1.25, 2.0), (0.0, 0.0, 0.0, 1.0))
    assert [(t.parent, t.child) for t in found] == [('map', 'odom'), ('odom', 'base_link')]
    assert (found[1].x, found[1].y) == (1.25, 2.0)


def test_markers_and_points() -> None:
    track = _track()
    assert views.trajectory_points(track) == [(1.0, 2.0), (1.25, 2.0), (1.25, 2.0)]
    agent = views.agent_marker(track)
    assert agent is not None and agent.frame == 'odom'
    assert agent.yaw == pytest.approx(math.radians(-90))   # facing south, REP-103
    (wp,) = views.waypoint_markers(track)
    assert (wp.frame, wp.x, wp.y, wp.label) == ('map', 0.0, 3 * CELL_SIZE_M, '1 object_map')
    assert wp.yaw == pytest.approx(math.pi / 2)              # map rot 0 = up = +y
    assert views.agent_marker(views.EpisodeTrack()) is None


def test_malformed_map_messages_are_view_errors() -> None:
    names = list(MAP_CHANNELS)
    conf = views.semantic_confidences(names, 37, 37, np.zeros(len(names) * 37 * 37))
    assert conf.shape == (len(names), 37, 37)
    with pytest.raises(views.ViewError, match='not 21 classes'):
        views.semantic_confidences(names, 37, 37, np.zeros(10))
    grid = views.occupancy_in_map_order(2, 3, [0, 0, 0, 100, 100, -1])
    assert grid.tolist() == [[100, 100, -1], [0, 0, 0]]      # bottom-up rows flipped
    with pytest.raises(views.ViewError, match='not 2 x 2'):
        views.occupancy_in_map_order(2, 2, [0])


def test_map_picture_is_rgb_with_the_fridge_colour() -> None:
    conf = np.zeros((len(MAP_CHANNELS), 37, 37), np.float32)
    conf[-1, 10:25, 10:25] = 1.0
    conf[list(MAP_CHANNELS).index('Fridge'), 12, 12] = 1.0
    picture = views.map_picture(conf, list(MAP_CHANNELS), None, _track(), ['title'])
    assert picture.dtype == np.uint8 and picture.ndim == 3 and picture.shape[2] == 3


def test_camera_message_checks_sizes_and_keeps_the_pixels() -> None:
    pixels = bytes(range(256)) * 3
    msg = fm.camera_message(16, 16, 'rgb8', 48, pixels, 5_000_000_001, 'camera')
    assert pixels in msg.encode()
    with pytest.raises(views.ViewError, match='has 7 bytes'):
        fm.camera_message(300, 300, 'rgb8', 900, b'garbage', 0, 'camera')
    with pytest.raises(views.ViewError, match="encoding 'yuv422'"):
        fm.camera_message(2, 2, 'yuv422', 4, b'1234', 0, 'camera')


def test_picture_message_is_a_png() -> None:
    rgb = np.zeros((20, 30, 3), np.uint8)
    rgb[5:10, 5:10] = (255, 0, 0)
    assert b'\x89PNG' in fm.picture_message(rgb, 0).encode()
    with pytest.raises(views.ViewError, match='uint8'):
        fm.picture_message(np.zeros((4, 4), np.float32), 0)


def test_scenes_and_transforms_encode() -> None:
    track = _track()
    waypoints = fm.waypoint_scene(track, 1).encode()
    assert b'1 object_map' in waypoints and b'map' in waypoints
    assert b'odom' in fm.trajectory_scene(track, 1).encode()
    tf = fm.transforms_message(views.transforms(track, (1.0, 2.0), (0, 0, 0, 1)), 1).encode()
    assert b'base_link' in tf
    assert fm.trajectory_scene(views.EpisodeTrack(), 1).encode()   # empty: still a message
