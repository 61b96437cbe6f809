"""The docs' Foxglove picture is drawn from a bag's messages (a small bag written here)."""

from __future__ import annotations

import array
from pathlib import Path

import numpy as np
from nav_msgs.msg import OccupancyGrid
from rclpy.serialization import serialize_message

from amslam_bringup.foxglove_mockup import PANEL_H, PANEL_W, main, mockup
from amslam_common.conversions import to_image_msg
from amslam_common.vocabulary import MAP_CHANNELS
from amslam_msgs.msg import AgentState, SemanticMap
from amslam_ros2cli.rosbag2.writer import BagWriter
from tests.bringup.foxglove_peer import semantic_map
from tests.support.talker import known_image


def _bag(folder: Path) -> Path:
    smap = SemanticMap(class_names=list(MAP_CHANNELS))
    smap.info.width = smap.info.height = 37
    conf = semantic_map(len(MAP_CHANNELS))
    smap.confidences = array.array('f', conf.tobytes())
    grid = OccupancyGrid(info=smap.info)
    grid.data = array.array('b', np.where(conf[-1] > 0.5, 0, -1).astype(np.int8).tobytes())
    messages = [('/camera/image_raw', 'sensor_msgs/msg/Image', to_image_msg(known_image(3))),
                ('/amslam/semantic_map', 'amslam_msgs/msg/SemanticMap', smap),
                ('/map', 'nav_msgs/msg/OccupancyGrid', grid)]
    messages += [('/amslam/agent_state', 'amslam_msgs/msg/AgentState',
                  AgentState(x=0.25 * k, y=0.0, rotation=90, step_count=k,
                             last_action='MoveAhead')) for k in range(3)]
    with BagWriter(folder) as writer:
        for k, (topic, type_name, msg) in enumerate(messages):
            writer.add_topic(topic, type_name)
            writer.write(topic, serialize_message(msg), 1_000 + k)
    return folder


def test_mockup_has_four_panels_from_the_bag(tmp_path: Path) -> None:
    bag = _bag(tmp_path / 'bag')
    result = {'waypoints': [{'row': 15, 'col': 18, 'rotation': 0, 'source': 'object_map'}]}
    picture = mockup(bag, result, step=None)
    assert picture.shape == (2 * PANEL_H, 2 * PANEL_W, 3)
    assert main([str(bag), '--step', '1', '--out', str(tmp_path / 'out.png')]) == 0
    assert (tmp_path / 'out.png').stat().st_size > 10_000
