"""A test peer for the Foxglove bridge: a camera, a latched semantic map and /map, odometry.

    python -m tests.bringup.foxglove_peer [--seed 11]      (from the repository root)

Publishes ``/camera/image_raw`` (the known image of tests.support.talker, 10 Hz; every fifth
one malformed: 7 bytes of data), latched
``/amslam/semantic_map`` (a Fridge on free floor) and ``/map``, ``/amslam/agent_state`` (step 0)
and ``/odom`` once per second, and (after the first state reached a subscriber) one latched
``/amslam/planning/waypoint``.
"""

from __future__ import annotations

import argparse
import array

import numpy as np

from amslam_common.dds import use_loopback
from tests.support.talker import known_image


def semantic_map(classes: int, size: int = 37) -> np.ndarray:
    conf = np.zeros((classes, size, size), np.float32)
    conf[-1, 10:27, 10:27] = 1.0                  # navigable
    conf[10, 12:14, 16:20] = 0.9                  # channel 10 (Fridge)
    return conf


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument('--seed', type=int, default=11)
    args = parser.parse_args()
    use_loopback()
    import rclpy
    from nav_msgs.msg import OccupancyGrid, Odometry
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Image

    from amslam_common.conversions import to_image_msg
    from amslam_common.vocabulary import MAP_CHANNELS
    from amslam_msgs.msg import AgentState, SemanticMap, Waypoint

    rclpy.init(args=[])
    node = rclpy.create_node('foxglove_peer')
    steps = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    images = node.create_publisher(Image, '/camera/image_raw', steps)
    states = node.create_publisher(AgentState, '/amslam/agent_state', steps)
    odoms = node.create_publisher(Odometry, '/odom', steps)
    conf = semantic_map(len(MAP_CHANNELS))
    smap = SemanticMap(class_names=list(MAP_CHANNELS))
    smap.header.frame_id = 'map'
    smap.info.width = smap.info.height = 37
    smap.info.resolution = 0.25
    smap.confidences = array.array('f', conf.tobytes())
    node.create_publisher(SemanticMap, '/amslam/semantic_map', latched).publish(smap)
    grid = OccupancyGrid()
    grid.info = smap.info
    grid.data = array.array('b', np.where(conf[-1] > 0.5, 0, -1).astype(np.int8)[::-1].tobytes())
    node.create_publisher(OccupancyGrid, '/map', latched).publish(grid)
    waypoints = node.create_publisher(Waypoint, '/amslam/planning/waypoint', latched)
    image = to_image_msg(known_image(args.seed))
    image.header.frame_id = 'camera'

    bad = Image(height=300, width=300, encoding='rgb8', step=900, data=b'garbage')
    ticks = [0, 0]

    def tick() -> None:
        ticks[0] += 1
        image.header.stamp = node.get_clock().now().to_msg()
        images.publish(bad if ticks[0] % 5 == 0 else image)     # the bridge must survive it

    sent: list[Waypoint] = []

    def slow_tick() -> None:
        states.publish(AgentState(x=1.0, y=2.0, rotation=90, horizon=30, step_count=0))
        odom = Odometry()
        odom.header.frame_id, odom.child_frame_id = 'odom', 'base_link'
        odom.pose.pose.position.x, odom.pose.pose.position.y = 1.0, 2.0
        odom.pose.pose.orientation.w = 1.0
        odoms.publish(odom)
        ticks[1] += 1
        if ticks[1] >= 3 and waypoints.get_subscription_count() and not sent:  # after step 0
            sent.append(Waypoint(row=15, col=18, rotation=0, horizon=30, source='object_map',
                                 reason='Fridge: most confident'))
            waypoints.publish(sent[0])

    node.create_timer(0.1, tick)
    node.create_timer(1.0, slow_tick)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
