"""ros2 topic list | echo | hz | info."""

from __future__ import annotations

import itertools
import statistics
import sys
import time
from typing import Any

from amslam_ros2cli import yaml_format
from amslam_ros2cli.graph import cli_node, settle, wait_for
from amslam_ros2cli.interfaces import InterfaceError, import_type


def _topics(node: Any) -> list[tuple[str, list[str]]]:
    return sorted(node.get_topic_names_and_types())


def list_topics(show_types: bool) -> int:
    with cli_node('topic_list') as node:
        topics = settle(node, lambda: _topics(node))
    for name, types in topics:
        print(f"{name} [{', '.join(types)}]" if show_types else name)
    return 0


def _topic_type(node: Any, topic: str, timeout_s: float) -> str | None:
    def lookup() -> str | None:
        for name, types in node.get_topic_names_and_types():
            if name == topic and types:
                return types[0]
        return None

    wait_for(node, lambda: lookup() is not None, timeout_s)
    return lookup()


def _qos_for(node: Any, topic: str, latest_only: bool = False, timeout_s: float = 0.0) -> Any:
    """Match the publishers: transient local / reliable only when every publisher offers it.
    ``latest_only`` (echo --once): of a transient-local history keep only the newest message.
    Waits up to ``timeout_s`` for a publisher to be discovered: the topic's name may come from a
    subscription first, and a volatile reader chosen then never gets a latched message."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    wait_for(node, lambda: bool(node.get_publishers_info_by_topic(topic)), timeout_s)
    infos = node.get_publishers_info_by_topic(topic)
    qos = QoSProfile(depth=10)
    if infos and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos):
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
        if latest_only:
            qos.depth = 1
    if infos and any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos):
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    return qos


def echo(topic: str, once: bool, field: str | None, no_arr: bool, truncate: int,
         timeout_s: float) -> int:
    import rclpy

    with cli_node('topic_echo') as node:
        type_name = _topic_type(node, topic, timeout_s)
        if type_name is None:
            print(f'Could not determine the type for the passed topic {topic}', file=sys.stderr)
            return 1
        try:
            msg_type = import_type(type_name)
        except InterfaceError as error:
            print(f'The message type {type_name} is invalid: {error}', file=sys.stderr)
            return 1
        received: list[Any] = []
        node.create_subscription(msg_type, topic, received.append,
                                 _qos_for(node, topic, latest_only=once, timeout_s=timeout_s))
        limit = None if truncate < 0 else truncate
        while rclpy.ok(context=node.context):
            rclpy.spin_once(node, timeout_sec=0.1)
            while received:
                msg = received.pop(0)
                try:
                    value = msg if field is None else yaml_format.get_field(msg, field)
                except KeyError as error:
                    print(error.args[0], file=sys.stderr)
                    return 1
                print(yaml_format.field_to_yaml(value, limit, no_arr), end='')
                print('---', flush=True)
                if once:
                    return 0
    return 0


def hz(topic: str, window: int, duration_s: float | None, timeout_s: float) -> int:
    import rclpy

    with cli_node('topic_hz') as node:
        type_name = _topic_type(node, topic, timeout_s)
        if type_name is None:
            print(f'Could not determine the type for the passed topic {topic}', file=sys.stderr)
            return 1
        stamps: list[float] = []

        def on_message(_: Any) -> None:
            stamps.append(time.monotonic())
            del stamps[:-window - 1]

        node.create_subscription(import_type(type_name), topic, on_message,
                                 _qos_for(node, topic, timeout_s=timeout_s), raw=True)
        start = next_report = time.monotonic()
        while rclpy.ok(context=node.context):
            rclpy.spin_once(node, timeout_sec=0.05)
            now = time.monotonic()
            if now >= next_report + 1.0:
                next_report = now
                _report_rate(stamps)
            if duration_s is not None and now - start >= duration_s:
                return 0
    return 0


def _report_rate(stamps: list[float]) -> None:
    if len(stamps) < 2:
        print('no new messages', flush=True)
        return
    gaps = [b - a for a, b in itertools.pairwise(stamps)]
    mean = statistics.fmean(gaps)
    std = statistics.pstdev(gaps)
    print(f'average rate: {1.0 / mean:.3f}\n\tmin: {min(gaps):.3f}s max: {max(gaps):.3f}s '
          f'std dev: {std:.5f}s window: {len(stamps)}', flush=True)


def _describe_endpoint(info: Any, kind: str) -> list[str]:
    qos = info.qos_profile
    gid = '.'.join(f'{b:02x}' for b in info.endpoint_gid)

    def duration(d: Any) -> str:
        ns = d.nanoseconds
        return 'Infinite' if ns >= 2**63 - 1 or ns == 0x7FFFFFFFFFFFFFFF else f'{ns} nanoseconds'

    return [
        f'Node name: {info.node_name}',
        f'Node namespace: {info.node_namespace}',
        f'Topic type: {info.topic_type}',
        f'Endpoint type: {kind}',
        f'GID: {gid}',
        'QoS profile:',
        f'  Reliability: {qos.reliability.name}',
        f'  History (Depth): {qos.history.name} ({qos.depth})',
        f'  Durability: {qos.durability.name}',
        f'  Lifespan: {duration(qos.lifespan)}',
        f'  Deadline: {duration(qos.deadline)}',
        f'  Liveliness: {qos.liveliness.name}',
        f'  Liveliness lease duration: {duration(qos.liveliness_lease_duration)}',
        '',
    ]


def info(topic: str, verbose: bool, timeout_s: float) -> int:
    with cli_node('topic_info') as node:
        type_name = _topic_type(node, topic, timeout_s)
        if type_name is None:
            print(f"Unknown topic '{topic}'", file=sys.stderr)
            return 1
        settle(node, lambda: (len(node.get_publishers_info_by_topic(topic)),
                              len(node.get_subscriptions_info_by_topic(topic))), minimum_s=0.3)
        pubs = node.get_publishers_info_by_topic(topic)
        subs = [s for s in node.get_subscriptions_info_by_topic(topic)
                if not s.node_name.startswith('_ros2cli_')]
    lines = [f'Type: {type_name}', '']
    lines.append(f'Publisher count: {len(pubs)}')
    lines.append('')
    if verbose:
        for pub in pubs:
            lines += _describe_endpoint(pub, 'PUBLISHER')
    lines.append(f'Subscription count: {len(subs)}')
    if verbose:
        lines.append('')
        for sub in subs:
            lines += _describe_endpoint(sub, 'SUBSCRIPTION')
    print('\n'.join(lines).rstrip('\n'))
    return 0
