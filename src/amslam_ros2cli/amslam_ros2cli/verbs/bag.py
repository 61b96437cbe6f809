"""ros2 bag record | info | play, over rosbag2's MCAP storage (amslam_ros2cli.rosbag2)."""

from __future__ import annotations

import signal
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from amslam_ros2cli.graph import cli_node, settle
from amslam_ros2cli.interfaces import InterfaceError, import_type
from amslam_ros2cli.rosbag2.metadata import MetadataError, format_info, read_metadata
from amslam_ros2cli.rosbag2.qos import playback_profile, to_rclpy
from amslam_ros2cli.rosbag2.reader import BagReader, BagReadError
from amslam_ros2cli.rosbag2.recording import TopicRecorder
from amslam_ros2cli.rosbag2.writer import BagWriteError, BagWriter

POLL_S = 0.1


def _log(text: str) -> None:
    print(text, flush=True)


def default_bag_name(now: datetime | None = None) -> str:
    """rosbag2's default folder name: rosbag2_YYYY_MM_DD-HH_MM_SS."""
    return (now or datetime.now()).strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


class _Stop:
    """SIGTERM (and SIGINT) ask the loop to stop; the bag is closed properly either way."""

    def __init__(self) -> None:
        self.requested = False

    def __call__(self, *_: Any) -> None:
        self.requested = True


def record(topics: list[str], all_topics: bool, output: str | None,
           max_duration_s: float | None) -> int:
    if not all_topics and not topics:
        print('Need to specify at least one topic, or -a to record all topics', file=sys.stderr)
        return 2
    import rclpy

    try:
        writer = BagWriter(Path(output or default_bag_name()))
    except (BagWriteError, OSError) as error:
        print(error, file=sys.stderr)
        return 1
    stop = _Stop()
    signal.signal(signal.SIGTERM, stop)
    try:
        with cli_node('bag_record') as node:
            recorder = TopicRecorder(node, writer, None if all_topics else topics, log=_log)
            _log(f"Recording to '{writer.folder}' (storage mcap). Press Ctrl-C to stop.")
            start = next_poll = time.monotonic()
            try:
                while rclpy.ok(context=node.context) and not stop.requested:
                    if time.monotonic() >= next_poll:
                        recorder.poll()
                        next_poll = time.monotonic() + POLL_S
                    rclpy.spin_once(node, timeout_sec=POLL_S / 2)
                    if max_duration_s is not None and time.monotonic() - start >= max_duration_s:
                        break
            except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
                pass
            recorder.stop()
            missing = recorder.missing()
    finally:
        summary = writer.close()
    if missing:
        _log(f"Never saw a publisher of: {', '.join(missing)}")
    _log(f'Recording stopped: {summary.message_count} messages on {len(summary.topics)} topics '
         f"in '{writer.folder}'")
    return 0


def info(bag_path: str) -> int:
    path = Path(bag_path)
    try:
        reader = BagReader(path)
        try:
            summary = read_metadata(path) if path.is_dir() else reader.summary()
        except MetadataError:
            summary = reader.summary()
    except (BagReadError, MetadataError) as error:
        print(error, file=sys.stderr)
        return 1
    print(format_info(summary, reader.size()))
    if reader.truncated:
        print(f"note: '{path}' was cut off before its recorder finished: the counts are the "
              'messages up to the cut', file=sys.stderr)
    return 0


def _publishers(node: Any, reader: BagReader, topics: list[str] | None) -> dict[str, Any]:
    publishers = {}
    for topic in reader.summary().topics:
        if topics and topic.name not in topics:
            continue
        try:
            msg_type = import_type(topic.type)
        except InterfaceError as error:
            _log(f"Skipping topic '{topic.name}': {error}")
            continue
        qos = to_rclpy(playback_profile(topic.offered_qos_profiles))
        publishers[topic.name] = node.create_publisher(msg_type, topic.name, qos)
    return publishers


def play(bag_path: str, rate: float, topics: list[str] | None, delay_s: float | None) -> int:
    """Publish every message at its recorded pace (divided by ``rate``), with the recorded QoS."""
    import rclpy

    if rate <= 0:
        print('--rate must be greater than 0', file=sys.stderr)
        return 2
    try:
        reader = BagReader(Path(bag_path))
        with cli_node('bag_play') as node:
            publishers = _publishers(node, reader, topics)
            if delay_s is None:  # no discovery daemon here: let subscribers match first
                settle(node, lambda: [p.get_subscription_count() for p in publishers.values()],
                       minimum_s=0.5, stable_s=0.4, maximum_s=3.0)
            else:
                settle(node, lambda: None, minimum_s=delay_s, stable_s=0.0, maximum_s=delay_s)
            count = _play_messages(reader, publishers, rate)
            for publisher in publishers.values():
                publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=2.0))
    except BagReadError as error:
        print(error, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
    _log(f'Played {count} messages on {len(publishers)} topics')
    return 0


def _play_messages(reader: BagReader, publishers: dict[str, Any], rate: float) -> int:
    first_ns, wall_start, count = None, time.monotonic(), 0
    for message in reader.messages(list(publishers)):
        publisher = publishers.get(message.topic)
        if publisher is None:
            continue
        if first_ns is None:
            first_ns = message.log_time_ns
        wait = wall_start + (message.log_time_ns - first_ns) / 1e9 / rate - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        publisher.publish(message.data)
        count += 1
    return count
