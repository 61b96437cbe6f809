"""A test peer for ros2 param and ros2 service call: declared parameters and a slow service.

    python tests/ros2cli/peer.py [--name param_peer] [--slow-s 2.0]

Parameters: ``local_predictor`` (string), ``rate`` (double in [0, 1], described), ``count``
(integer), ``frozen`` (read-only string), ``planner.map_wait_s`` (double, nested),
``names`` (string array). Service ``/peer/slow`` (std_srvs/Trigger) answers after --slow-s.
"""

from __future__ import annotations

import argparse
import time

from amslam_common.dds import use_loopback


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument('--name', default='param_peer')
    parser.add_argument('--slow-s', type=float, default=2.0)
    args = parser.parse_args()
    use_loopback()
    import rclpy
    from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
    from std_srvs.srv import Trigger

    rclpy.init(args=[])
    node = rclpy.create_node(args.name)
    node.declare_parameter('local_predictor', 'oracle')
    node.declare_parameter('rate', 0.5, ParameterDescriptor(
        description='how often, per step',
        floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1.0, step=0.0)]))
    node.declare_parameter('count', 3)
    node.declare_parameter('frozen', 'fixed', ParameterDescriptor(read_only=True))
    node.declare_parameter('planner.map_wait_s', 2.0)
    node.declare_parameter('names', ['a', 'b'])

    def slow(_: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        time.sleep(args.slow_s)
        response.success, response.message = True, f'answered after {args.slow_s:g} s'
        return response

    node.create_service(Trigger, '/peer/slow', slow)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
