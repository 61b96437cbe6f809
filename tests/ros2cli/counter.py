"""A test subscriber: counts the messages of one topic, prints each arrival.

    python tests/ros2cli/counter.py TOPIC TYPE [--idle-s 3] [--latched]

Prints ``subscribed`` once its subscription exists, then ``got N <stamp or ->`` per message, and
exits ``--idle-s`` seconds after the last message (the first one must come within 60 s).
"""

from __future__ import annotations

import argparse
import time

from amslam_common.dds import use_loopback


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument('topic')
    parser.add_argument('type')
    parser.add_argument('--idle-s', type=float, default=3.0)
    parser.add_argument('--latched', action='store_true')
    args = parser.parse_args()
    use_loopback()
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from amslam_ros2cli.interfaces import import_type

    rclpy.init(args=[])
    node = rclpy.create_node('counter')
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    if args.latched:
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    count, last = 0, [time.monotonic() + 60.0 - args.idle_s]

    def on_message(msg: object) -> None:
        nonlocal count
        count += 1
        last[0] = time.monotonic()
        header = getattr(msg, 'header', None)
        stamp = '-' if header is None else f'{header.stamp.sec}.{header.stamp.nanosec:09d}'
        print(f'got {count} {stamp}', flush=True)

    node.create_subscription(import_type(args.type), args.topic, on_message, qos)
    print('subscribed', flush=True)
    try:
        while time.monotonic() - last[0] < args.idle_s:
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
