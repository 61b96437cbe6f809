"""BagReader: a rosbag2 MCAP bag folder (or a lone .mcap file) read with the ``mcap`` library.

The summary comes from the MCAP file itself (statistics, channels, schemas), as rosbag2's MCAP
plugin reads it, so a bag whose metadata.yaml was lost (a recorder that was killed) still opens.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from mcap.exceptions import McapError
from mcap.reader import McapReader, make_reader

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
            stream, reader = self._open(file)
            with stream:
                try:
                    summary = reader.get_summary()
                except (McapError, ValueError) as error:
                    raise BagReadError(f'{file}: unreadable summary ({error})') from error
                if summary is None or summary.statistics is None:
                    raise BagReadError(f'{file}: no summary section (was recording cut off?)')
                stats = summary.statistics
                for channel_id, channel in summary.channels.items():
                    schema = summary.schemas.get(channel.schema_id)
                    topic = topics.setdefault(channel.topic, metadata.TopicSummary(
                        channel.topic, schema.name if schema else '',
                        _offers(channel.metadata.get('offered_qos_profiles', '')),
                        channel.metadata.get('topic_type_hash', ''), 0,
                        channel.message_encoding))
                    topic.message_count += stats.channel_message_counts.get(channel_id, 0)
                if stats.message_count:
                    start = min(start or stats.message_start_time, stats.message_start_time)
                    end = max(end or stats.message_end_time, stats.message_end_time)
        return metadata.BagSummary(
            relative_file_paths=[f.name for f in self.files], starting_time_ns=start or 0,
            duration_ns=(end - start) if start is not None and end is not None else 0,
            topics=list(topics.values()))

    def size(self) -> int:
        """Bytes on disk (the whole folder, as ros2 bag info counts them)."""
        if self.path.is_file():
            return self.path.stat().st_size
        return sum(f.stat().st_size for f in self.path.iterdir() if f.is_file())

    def messages(self, topics: Sequence[str] | None = None) -> Iterator[BagMessage]:
        for file in self.files:
            stream, reader = self._open(file)
            with stream:
                try:
                    for schema, channel, message in reader.iter_messages(
                            topics=list(topics) if topics else None, log_time_order=True):
                        yield BagMessage(channel.topic, schema.name if schema else '',
                                         message.data, message.log_time)
                except McapError as error:
                    raise BagReadError(f'{file}: {error}') from error


def _offers(text: str) -> list[QosProfile]:
    try:
        return from_yaml(text)
    except QosFormatError:
        return []
