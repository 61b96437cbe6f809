"""Mapping products through their ROS messages and back (no graph needed)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip('amslam_msgs.msg')

from builtin_interfaces.msg import Time

from amslam_mapping.explored_area import ExploredArea
from amslam_mapping.map_messages import (
    MapMessageError,
    explored_from_msg,
    explored_to_msg,
    occupancy_to_msg,
    semantic_map_from_msg,
    semantic_map_to_msg,
    store_from_msg,
    store_to_msg,
)
from amslam_mapping.small_objects import ObjectObservation, SmallObjectStore

STAMP = Time(sec=12, nanosec=34)


def test_semantic_map_round_trip() -> None:
    conf = np.random.default_rng(0).uniform(0, 1, (21, 37, 37)).astype(np.float32)
    msg = semantic_map_to_msg(conf, STAMP)
    assert msg.header.stamp == STAMP and msg.header.frame_id == 'map'
    assert msg.class_names[0] == 'ArmChair' and msg.class_names[-1] == 'Navigable'
    assert msg.info.width == msg.info.height == 37 and msg.info.resolution == 0.25
    assert msg.confidences[21 * 37 * 37 - 1] == conf[20, 36, 36]
    assert msg.confidences[1 * 37 * 37 + 2 * 37 + 3] == conf[1, 2, 3]   # the documented layout
    back = semantic_map_from_msg(msg)
    assert np.array_equal(back.confidences, conf)


def test_semantic_map_malformed() -> None:
    msg = semantic_map_to_msg(np.zeros((21, 37, 37), np.float32), STAMP)
    msg.class_names = msg.class_names[:-1]
    with pytest.raises(MapMessageError, match='map channels'):
        semantic_map_from_msg(msg)
    msg = semantic_map_to_msg(np.zeros((21, 37, 37), np.float32), STAMP)
    msg.info.width = 36
    with pytest.raises(MapMessageError, match='square'):
        semantic_map_from_msg(msg)


def test_occupancy_rows_bottom_up() -> None:
    grid = np.full((37, 37), -1, np.int8)
    grid[0, 0] = 100     # top-left of the map
    grid[36, 5] = 0
    msg = occupancy_to_msg(grid, STAMP)
    data = np.array(msg.data, dtype=np.int8).reshape(37, 37)
    assert data[36, 0] == 100 and data[0, 5] == 0
    assert msg.info.origin.position.x == pytest.approx(-4.625)


def test_explored_area_and_store_round_trip() -> None:
    area = ExploredArea()
    area.update((18, 18, 0))
    area.update((18, 19, 90))
    msg = explored_to_msg(area, STAMP)
    assert (msg.agent_row, msg.agent_col, msg.agent_rotation) == (18, 19, 90)
    back, pose = explored_from_msg(msg)
    assert pose == (18, 19, 90)
    assert np.array_equal(back.egocentric(), area.egocentric())
    store = SmallObjectStore()
    store.restore([ObjectObservation('Apple', (17, 18, 90), 45, 120, 0.875),
                   ObjectObservation('Mug', (16, 18, 0), 30, 90, 1.0)])
    smsg = store_to_msg(store, STAMP)
    assert [o.object_type for o in smsg.observations] == ['Apple', 'Mug']
    again = store_from_msg(smsg)
    assert again.best('Apple').map_pose == (17, 18, 90) and again.best('Apple').area == 120
    assert again.best('Mug').horizon_deg == 30
