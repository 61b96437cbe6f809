"""BagReader: a rosbag2 MCAP bag folder (or a lone .mcap file) read with the ``mcap`` library.

The summary comes from the MCAP file itself (statistics, channels, schemas), as rosbag2's MCAP
plugin reads it, so a bag without metadata.yaml still opens. A file that was cut off (its
recorder killed before it finished: no summary section) is read record by record up to the
cut: its complete chunks are kept, :attr:`BagReader.truncated` says so.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from struct import error as struct_error
from typing import BinaryIO

from mcap.exceptions import McapError
from mcap.reader import McapReader, make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from amslam_ros2cli.rosbag2 import metadata
from amslam_ros2cli.rosbag2.qos import QosFormatError, QosProfile, from_yaml


class BagReadError(ValueError):
    """A path that is not a readable rosbag2 MCAP bag."""


@dataclass(frozen=True)
class BagMessage:
    topic: str
    type: str
    data: bytes
    log_time_ns: int


def mcap_files(path: Path) -> list[Path]:
    """The MCAP files of a bag: metadata.yaml's list, else every .mcap in the folder."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise BagReadError(f"'{path}' is neither a bag folder nor an .mcap file")
    if (path / metadata.METADATA_FILE).is_file():
        files = metadata.read_metadata(path).relative_file_paths
        found = [path / f for f in files if (path / f).is_file()]
        if found:
            return found
    found = sorted(path.glob('*.mcap'))
    if not found:
        raise BagReadError(f"no .mcap file in '{path}'")
    return found


class BagReader:
    """Summary and messages (in log-time order) of one bag."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.files = mcap_files(self.path)
        self.truncated = False

    def _open(self, file: Path) -> tuple[BinaryIO, McapReader]:
        stream = file.open('rb')
        try:
            return stream, make_reader(stream)
        except (McapError, OSError, ValueError) as error:
            stream.close()
            raise BagReadError(f'{file}: not an MCAP file ({error})') from error

    def summary(self) -> metadata.BagSummary:
        topics: dict[str, metadata.TopicSummary] = {}
        start, end = None, None
        for file in self.files:
            channels, schemas, counts, first, last = self._file_summary(file)
            for channel_id, channel in channels.items():
                schema = schemas.get(channel.schema_id)
                topic = topics.setdefault(channel.topic, metadata.TopicSummary(
                    channel.topic, schema.name if schema else '',
                    _offers(channel.metadata.get('offered_qos_profiles', '')),
                    channel.metadata.get('topic_type_hash', ''), 0,
                    channel.message_encoding))
                topic.message_count += counts.get(channel_id, 0)
            if first is not None and last is not None:
                start = first if start is None else min(start, first)
                end = last if end is None else max(end, last)
        return metadata.BagSummary(
            relative_file_paths=[f.name for f in self.files], starting_time_ns=start or 0,
            duration_ns=(end - start) if start is not None and end is not None else 0,
            topics=list(topics.values()))

    def _file_summary(self, file: Path) -> tuple[dict[int, Channel], dict[int, Schema],
                                                 dict[int, int], int | None, int | None]:
        stream, reader = self._open(file)
        with stream:
            try:
                summary = reader.get_summary()
            except (McapError, ValueError):
                summary = None
        if summary is None or summary.statistics is None:
            return self._scan_summary(file)
        stats = summary.statistics
        has_messages = stats.message_count > 0
        return (summary.channels, summary.schemas, dict(stats.channel_message_counts),
                stats.message_start_time if has_messages else None,
                stats.message_end_time if has_messages else None)

    def _scan_summary(self, file: Path) -> tuple[dict[int, Channel], dict[int, Schema],
                                                 dict[int, int], int | None, int | None]:
        channels: dict[int, Channel] = {}
        schemas: dict[int, Schema] = {}
        counts: dict[int, int] = {}
        first, last = None, None
        for record in self._scan(file):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                first = record.log_time if first is None else min(first, record.log_time)
                last = record.log_time if last is None else max(last, record.log_time)
        return channels, schemas, counts, first, last

    def _scan(self, file: Path) -> Iterator[object]:
        """The records of a file in order, up to where it was cut off."""
        self.truncated = False
        with file.open('rb') as stream:
            try:
                yield from StreamReader(stream).records
            except (McapError, EOFError, ValueError, struct_error):
                self.truncated = True

    def size(self) -> int:
        """Bytes on disk (the whole folder, as ros2 bag info counts them)."""
        if self.path.is_file():
            return self.path.stat().st_size
        return sum(f.stat().st_size for f in self.path.iterdir() if f.is_file())

    def messages(self, topics: Sequence[str] | None = None) -> Iterator[BagMessage]:
        """Messages in log-time order (file order for a cut-off file)."""
        for file in self.files:
            stream, reader = self._open(file)
            with stream:
                try:
                    complete = reader.get_summary() is not None
                except (McapError, ValueError):
                    complete = False
                if complete:
                    for schema, channel, message in reader.iter_messages(
                            topics=list(topics) if topics else None, log_time_order=True):
                        yield BagMessage(channel.topic, schema.name if schema else '',
                                         message.data, message.log_time)
                else:
                    yield from self._scanned_messages(file, topics)

    def _scanned_messages(self, file: Path, topics: Sequence[str] | None
                          ) -> Iterator[BagMessage]:
        channels: dict[int, Channel] = {}
        schemas: dict[int, Schema] = {}
        for record in self._scan(file):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message) and record.channel_id in channels:
                channel = channels[record.channel_id]
                if topics and channel.topic not in topics:
                    continue
                schema = schemas.get(channel.schema_id)
                yield BagMessage(channel.topic, schema.name if schema else '', record.data,
                                 record.log_time)


def _offers(text: str) -> list[QosProfile]:
    try:
        return from_yaml(text)
    except QosFormatError:
        return []
