"""TopicRecorder: raw subscriptions of an rclpy node feeding a :class:`BagWriter`.

The ROS side of ``ros2 bag record`` (and of the orchestrator's episode bag). Like rosbag2's
recorder it polls the graph (:meth:`TopicRecorder.poll`, every 0.1 s by its caller), subscribes
to each wanted topic once a publisher offers it, asks for the QoS every publisher can serve
(reliable / transient local only when all offer it) and stores the offered profiles.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any

from amslam_ros2cli.interfaces import InterfaceError, import_type
from amslam_ros2cli.rosbag2.qos import QosProfile, from_rclpy, to_rclpy
from amslam_ros2cli.rosbag2.writer import BagWriter


def is_hidden(topic: str) -> bool:
    """A topic any of whose name tokens starts with '_' (rosbag2 skips them by default)."""
    return any(token.startswith('_') for token in topic.split('/') if token)


RECORD_DEPTH = 100
"""Keep-last depth of the recorder's subscriptions: room for bursts while the writer works."""


def request_profile(offers: list[QosProfile]) -> QosProfile:
    """The subscription QoS that matches every offer (rosbag2's adapt_request_to_offers)."""
    reliable = bool(offers) and all(o.reliability == 'reliable' for o in offers)
    latched = bool(offers) and all(o.durability == 'transient_local' for o in offers)
    depth = max([RECORD_DEPTH, *(o.depth for o in offers)])
    return QosProfile(depth=depth, reliability='reliable' if reliable else 'best_effort',
                      durability='transient_local' if latched else 'volatile')


class TopicRecorder:
    """Subscribes ``node`` to the wanted topics as they appear; writes what arrives."""

    def __init__(self, node: Any, writer: BagWriter, topics: Iterable[str] | None = None,
                 exclude: Iterable[str] = (),
                 log: Callable[[str], None] = print) -> None:
        self.node, self.writer, self.log = node, writer, log
        self.wanted = None if topics is None else {_absolute(t) for t in topics}
        self.exclude = {_absolute(t) for t in exclude}
        self.subscriptions: dict[str, Any] = {}
        self.skipped: set[str] = set()

    def poll(self) -> list[str]:
        """Subscribe to the wanted topics that have a publisher now; the new topic names."""
        new = []
        for name, types in self.node.get_topic_names_and_types():
            if name in self.subscriptions or name in self.skipped or not self._wants(name):
                continue
            infos = self.node.get_publishers_info_by_topic(name)
            if not infos or not types:
                continue
            if self._subscribe(name, types[0], infos):
                new.append(name)
        return new

    def missing(self) -> list[str]:
        """Requested topics not subscribed yet."""
        return sorted((self.wanted or set()) - set(self.subscriptions))

    def _wants(self, name: str) -> bool:
        if name in self.exclude:
            return False
        if self.wanted is None:
            return not is_hidden(name)
        return name in self.wanted

    def _subscribe(self, name: str, type_name: str, infos: list[Any]) -> bool:
        try:
            msg_type = import_type(type_name)
        except InterfaceError as error:
            self.log(f"Skipping topic '{name}': {error}")
            self.skipped.add(name)
            return False
        offers = [from_rclpy(info.qos_profile) for info in infos]
        type_hash = str(infos[0].topic_type_hash) if hasattr(infos[0], 'topic_type_hash') else ''
        try:
            self.writer.add_topic(name, type_name, offers, type_hash)
        except (InterfaceError, ValueError) as error:
            self.log(f"Skipping topic '{name}': no usable definition of {type_name} ({error})")
            self.skipped.add(name)
            return False
        self.subscriptions[name] = self.node.create_subscription(
            msg_type, name, self._writer_for(name), to_rclpy(request_profile(offers)), raw=True)
        self.log(f"Subscribed to topic '{name}'")
        return True

    def _writer_for(self, topic: str) -> Callable[[bytes], None]:
        def write(data: bytes) -> None:
            if not self.writer.closed:
                self.writer.write(topic, data, time.time_ns())

        return write

    def stop(self) -> None:
        """Drop the subscriptions (the writer stays open for the caller to close)."""
        for subscription in self.subscriptions.values():
            self.node.destroy_subscription(subscription)
        self.subscriptions.clear()


def _absolute(topic: str) -> str:
    return topic if topic.startswith('/') else f'/{topic}'
