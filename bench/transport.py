"""Transport benchmark: what moving frames and service calls between two processes costs.

    .venv/bin/python bench/transport.py [--images 300] [--burst-seconds 3] [--calls 300]

Prints one JSON object: sensor_msgs/Image 300x300 rgb8 one-way latency p50/p99 (ms) at a paced
rate, sustained throughput (msg/s received while published as fast as possible for a few
seconds), amslam_msgs Step
service round trip p50/p99 (ms), and the numpy <-> Image conversion cost (ms). Both processes use
the loopback DDS profile and a private ROS_DOMAIN_ID. Targets: image p50 < 3 ms, >= 300 img/s,
service p50 < 2 ms.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.dds import use_loopback

SIZE = 300


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if values else float('nan')


def run_peer() -> int:
    """The other process: receives images, answers Step calls, reports on request."""
    use_loopback()
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Image
    from std_msgs.msg import String

    from amslam_msgs.srv import Step

    rclpy.init()
    node = rclpy.create_node('bench_peer')
    latencies: dict[str, list[float]] = {'paced': [], 'burst': []}
    arrivals: list[float] = []
    done = {'flag': False}

    def on_image(msg: Image) -> None:
        now = time.time_ns()
        sent = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        phase = msg.header.frame_id
        latencies.setdefault(phase, []).append((now - sent) / 1e6)
        if phase == 'burst':
            arrivals.append(time.perf_counter())

    def on_step(request: Step.Request, response: Step.Response) -> Step.Response:
        response.success = request.action == 'MoveAhead'
        response.message = '' if response.success else f'unknown action {request.action}'
        return response

    def on_control(msg: String) -> None:
        if msg.data == 'report':
            done['flag'] = True

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(Image, '/bench/image', on_image, qos)
    node.create_subscription(String, '/bench/control', on_control, 10)
    node.create_service(Step, '/bench/step', on_step)
    while not done['flag']:
        rclpy.spin_once(node, timeout_sec=0.1)
    span = arrivals[-1] - arrivals[0] if len(arrivals) > 1 else float('nan')
    report = {
        'paced_latencies_ms': latencies.get('paced', []),
        'burst_received': len(arrivals),
        'burst_rate': (len(arrivals) - 1) / span if len(arrivals) > 1 else 0.0,
    }
    print(json.dumps(report), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


def _wait_matched(node: Any, publisher: Any, timeout_s: float = 20.0) -> None:
    import rclpy

    deadline = time.monotonic() + timeout_s
    while publisher.get_subscription_count() == 0:
        if time.monotonic() > deadline:
            raise RuntimeError('the peer process never subscribed')
        rclpy.spin_once(node, timeout_sec=0.05)


def _stamp(msg: Any, phase: str) -> None:
    now = time.time_ns()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 1_000_000_000)
    msg.header.frame_id = phase


def conversion_cost(repeats: int = 300) -> dict[str, float]:
    from amslam_common.conversions import from_image_msg, to_image_msg

    frame = np.random.default_rng(0).integers(0, 256, (SIZE, SIZE, 3), dtype=np.uint8)
    start = time.perf_counter()
    for _ in range(repeats):
        msg = to_image_msg(frame)
    to_ms = (time.perf_counter() - start) / repeats * 1e3
    start = time.perf_counter()
    for _ in range(repeats):
        back = from_image_msg(msg, 'rgb8')
    from_ms = (time.perf_counter() - start) / repeats * 1e3
    assert np.array_equal(back, frame)
    return {'numpy_to_image_ms': to_ms, 'image_to_numpy_ms': from_ms}


def run_main(args: argparse.Namespace) -> int:
    domain = random.randint(100, 200)
    use_loopback(domain_id=domain)
    peer = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), '--peer'],
                            stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        result = _measure(args)
        out, _ = peer.communicate(timeout=30)
    finally:
        if peer.poll() is None:
            peer.kill()
    report = json.loads(out.strip().splitlines()[-1])
    paced = report['paced_latencies_ms'][5:]  # the first few include discovery warm-up
    result.update({
        'image_latency_p50_ms': percentile(paced, 50),
        'image_latency_p99_ms': percentile(paced, 99),
        'image_throughput_msgs_per_s': report['burst_rate'],
        'burst_received': report['burst_received'],
        'ros_domain_id': domain,
        'dds_profile': os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE', 'system'),
    })
    result.update(conversion_cost())
    result['targets_met'] = {
        'image_p50_lt_3ms': result['image_latency_p50_ms'] < 3.0,
        'throughput_ge_300': result['image_throughput_msgs_per_s'] >= 300.0,
        'service_p50_lt_2ms': result['service_p50_ms'] < 2.0,
    }
    print(json.dumps(result, indent=2))
    return 0


def _measure(args: argparse.Namespace) -> dict[str, Any]:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Image
    from std_msgs.msg import String

    from amslam_common.calls import call
    from amslam_common.conversions import to_image_msg
    from amslam_msgs.srv import Step

    rclpy.init()
    node = rclpy.create_node('bench_main')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    publisher = node.create_publisher(Image, '/bench/image', qos)
    control = node.create_publisher(String, '/bench/control', 10)
    client = node.create_client(Step, '/bench/step')
    _wait_matched(node, publisher)
    client.wait_for_service(timeout_sec=20.0)
    time.sleep(0.5)
    frame = np.random.default_rng(1).integers(0, 256, (SIZE, SIZE, 3), dtype=np.uint8)
    msg = to_image_msg(frame)
    for _ in range(args.images):  # paced: latency without queueing
        _stamp(msg, 'paced')
        publisher.publish(msg)
        time.sleep(0.01)
    time.sleep(0.3)
    start = time.perf_counter()
    published = 0
    while time.perf_counter() - start < args.burst_seconds:  # as fast as possible, sustained
        _stamp(msg, 'burst')
        publisher.publish(msg)
        published += 1
    publish_rate = published / (time.perf_counter() - start)
    time.sleep(0.5)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    round_trips = []
    request = Step.Request(action='MoveAhead')
    for _ in range(args.calls):
        start = time.perf_counter()
        response = call(executor, client, request, timeout_s=5.0)
        round_trips.append((time.perf_counter() - start) * 1e3)
        assert response.success
    for _ in range(20):
        control.publish(String(data='report'))
        time.sleep(0.05)
    node.destroy_node()
    rclpy.shutdown()
    return {
        'image_size': f'{SIZE}x{SIZE} rgb8',
        'paced_images': args.images,
        'burst_seconds': args.burst_seconds,
        'burst_published': published,
        'burst_publish_rate': publish_rate,
        'service_calls': args.calls,
        'service_p50_ms': percentile(round_trips[10:], 50),
        'service_p99_ms': percentile(round_trips[10:], 99),
        'service_mean_ms': statistics.fmean(round_trips[10:]),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--peer', action='store_true', help=argparse.SUPPRESS)
    parser.add_argument('--images', type=int, default=300)
    parser.add_argument('--burst-seconds', type=float, default=3.0)
    parser.add_argument('--calls', type=int, default=300)
    args = parser.parse_args()
    return run_peer() if args.peer else run_main(args)


if __name__ == '__main__':
    sys.exit(main())
