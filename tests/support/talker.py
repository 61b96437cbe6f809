"""A test peer: publishes a known image and a latched agent state, answers an echo service.

    python tests/support/talker.py [--seed N] [--name talker]
"""

from __future__ import annotations

import argparse

import numpy as np

from amslam_common.dds import use_loopback


def known_image(seed: int, height: int = 300, width: int = 300) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (height, width, 3), dtype=np.uint8)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument('--seed', type=int, default=7)
    parser.add_argument('--name', default='talker')
    args = parser.parse_args()
    use_loopback()
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Image
    from std_srvs.srv import SetBool

    from amslam_common.conversions import to_image_msg
    from amslam_msgs.msg import AgentState

    rclpy.init()
    node = rclpy.create_node(args.name)
    images = node.create_publisher(Image, '/test/image', QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE))
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    states = node.create_publisher(AgentState, '/test/agent_state', latched)
    states.publish(AgentState(x=1.25, y=-0.5, rotation=90, horizon=30,
                              held_object_type='Apple', step_count=3))
    msg = to_image_msg(known_image(args.seed))
    msg.header.frame_id = 'camera'

    def tick() -> None:
        msg.header.stamp = node.get_clock().now().to_msg()
        images.publish(msg)

    def on_set(request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        response.success = bool(request.data)
        response.message = 'yes' if request.data else 'refused: data is false'
        return response

    node.create_timer(0.05, tick)
    node.create_service(SetBool, '/test/set_bool', on_set)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
