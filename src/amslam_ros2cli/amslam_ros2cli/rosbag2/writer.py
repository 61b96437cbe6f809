"""BagWriter: serialized (CDR) messages into a rosbag2 MCAP bag folder, with the ``mcap`` library.

No rclpy: the caller hands over CDR bytes (``rclpy.serialization.serialize_message`` or a raw
subscription) and the publishers' offered QoS. :meth:`BagWriter.close` finishes the MCAP file
(summary, statistics) and writes ``metadata.yaml``; until then the folder holds a growing MCAP.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from mcap.records import Schema
from mcap.writer import CompressionType, Writer
from mcap_ros2.decoder import DecoderFactory

from amslam_ros2cli.rosbag2 import metadata
from amslam_ros2cli.rosbag2.definitions import SCHEMA_ENCODING, message_definition
from amslam_ros2cli.rosbag2.qos import QosProfile, to_yaml

PROFILE = 'ros2'
LIBRARY = 'amslam_ros2cli rosbag2 writer (python mcap)'


class BagWriteError(RuntimeError):
    """A bag that cannot be written: the folder exists, an unknown topic, a closed bag."""


@dataclass
class _Topic:
    channel_id: int
    summary: metadata.TopicSummary


class BagWriter:
    """One bag folder: ``<folder>/<folder name>_0.mcap`` and ``metadata.yaml`` on close."""

    def __init__(self, folder: Path, compression: str = 'zstd') -> None:
        self.folder = Path(folder)
        try:
            chunk_compression = CompressionType[compression.upper()]
        except KeyError as error:
            raise BagWriteError(f"unknown compression '{compression}' (none, lz4, zstd)") from error
        if self.folder.exists():
            raise BagWriteError(f"Output folder '{self.folder}' already exists.")
        self.folder.mkdir(parents=True)
        self.file_name = f'{self.folder.name}_0.mcap'
        self._stream = (self.folder / self.file_name).open('wb')
        self._mcap = Writer(self._stream, compression=chunk_compression)
        self._mcap.start(profile=PROFILE, library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, _Topic] = {}
        self._first_ns: int | None = None
        self._last_ns = 0
        self.closed = False

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        self.close()

    @property
    def topics(self) -> list[str]:
        return list(self._topics)

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(t.summary.message_count for t in self._topics.values())

    def _schema_id(self, type_name: str) -> int:
        if type_name not in self._schemas:
            text = message_definition(type_name)
            # The check every reader makes first: the definition text parses.
            DecoderFactory().decoder_for('cdr', Schema(id=0, name=type_name,
                                                       encoding=SCHEMA_ENCODING,
                                                       data=text.encode()))
            self._schemas[type_name] = self._mcap.register_schema(type_name, SCHEMA_ENCODING,
                                                                  text.encode())
        return self._schemas[type_name]

    def add_topic(self, name: str, type_name: str, offered_qos: Sequence[QosProfile] = (),
                  type_hash: str = '') -> None:
        """Declare a topic before its first message (again: ignored, as rosbag2 does)."""
        self._check_open()
        if name in self._topics:
            return
        schema_id = self._schema_id(type_name)
        channel_id = self._mcap.register_channel(
            name, metadata.SERIALIZATION, schema_id,
            {'offered_qos_profiles': to_yaml(offered_qos), 'topic_type_hash': type_hash})
        self._topics[name] = _Topic(channel_id, metadata.TopicSummary(
            name, type_name, list(offered_qos), type_hash))

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """One CDR message, received at ``log_time_ns`` (ns since the epoch)."""
        self._check_open()
        entry = self._topics.get(topic)
        if entry is None:
            raise BagWriteError(f'Unknown message topic "{topic}": add_topic() first')
        self._mcap.add_message(entry.channel_id, log_time=int(log_time_ns), data=bytes(data),
                               publish_time=int(publish_time_ns or log_time_ns),
                               sequence=entry.summary.message_count)
        entry.summary.message_count += 1
        self._first_ns = log_time_ns if self._first_ns is None else min(self._first_ns,
                                                                          log_time_ns)
        self._last_ns = max(self._last_ns, log_time_ns)

    def summary(self) -> metadata.BagSummary:
        start = self._first_ns or 0
        return metadata.BagSummary(
            relative_file_paths=[self.file_name], starting_time_ns=start,
            duration_ns=max(self._last_ns - start, 0) if self._first_ns is not None else 0,
            topics=[t.summary for t in self._topics.values()])

    def close(self) -> metadata.BagSummary:
        """Finish the MCAP file and write metadata.yaml (a second call does nothing)."""
        summary = self.summary()
        if self.closed:
            return summary
        self.closed = True
        self._mcap.add_metadata('rosbag2', {'ROS_DISTRO': metadata.ROS_DISTRO})
        self._mcap.finish()
        self._stream.close()
        metadata.write_metadata(self.folder, summary)
        return summary

    def _check_open(self) -> None:
        if self.closed:
            raise BagWriteError(f'the bag {self.folder} is closed')
