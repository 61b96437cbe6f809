"""A bag's summary: rosbag2's ``metadata.yaml`` (version 9) and ``ros2 bag info``'s text."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from amslam_ros2cli.rosbag2.qos import QosFormatError, QosProfile, from_dict, to_dict

METADATA_FILE = 'metadata.yaml'
METADATA_VERSION = 9
STORAGE_ID = 'mcap'
ROS_DISTRO = 'jazzy'
SERIALIZATION = 'cdr'


class MetadataError(ValueError):
    """A metadata.yaml that is not rosbag2's."""


@dataclass
class TopicSummary:
    """One topic of a bag: what rosbag2 keeps in ``topics_with_message_count``."""

    name: str
    type: str
    offered_qos_profiles: list[QosProfile] = field(default_factory=list)
    type_description_hash: str = ''
    message_count: int = 0
    serialization_format: str = SERIALIZATION


@dataclass
class BagSummary:
    """A whole bag: its files, time span (ns since the epoch) and topics."""

    relative_file_paths: list[str]
    starting_time_ns: int = 0
    duration_ns: int = 0
    topics: list[TopicSummary] = field(default_factory=list)
    ros_distro: str = ROS_DISTRO
    storage_identifier: str = STORAGE_ID

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics)


def _topic_dict(topic: TopicSummary) -> dict[str, Any]:
    return {
        'topic_metadata': {
            'name': topic.name, 'type': topic.type,
            'serialization_format': topic.serialization_format,
            'offered_qos_profiles': [to_dict(p) for p in topic.offered_qos_profiles],
            'type_description_hash': topic.type_description_hash,
        },
        'message_count': int(topic.message_count),
    }


def to_metadata_dict(summary: BagSummary) -> dict[str, Any]:
    """``{'rosbag2_bagfile_information': ...}`` with rosbag2's keys, in its order."""
    files = [{'path': path, 'starting_time': {'nanoseconds_since_epoch': summary.starting_time_ns},
              'duration': {'nanoseconds': summary.duration_ns},
              'message_count': summary.message_count} for path in summary.relative_file_paths]
    return {'rosbag2_bagfile_information': {
        'version': METADATA_VERSION,
        'storage_identifier': summary.storage_identifier,
        'duration': {'nanoseconds': summary.duration_ns},
        'starting_time': {'nanoseconds_since_epoch': summary.starting_time_ns},
        'message_count': summary.message_count,
        'topics_with_message_count': [_topic_dict(t) for t in summary.topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': list(summary.relative_file_paths),
        'files': files,
        'custom_data': None,
        'ros_distro': summary.ros_distro,
    }}


def write_metadata(folder: Path, summary: BagSummary) -> Path:
    path = folder / METADATA_FILE
    path.write_text(yaml.safe_dump(to_metadata_dict(summary), default_flow_style=False,
                                   sort_keys=False))
    return path


def _offers(value: Any) -> list[QosProfile]:
    if isinstance(value, str):  # metadata version 8 and older: a YAML text
        value = yaml.safe_load(value) if value.strip() else []
    if not isinstance(value, list):
        raise MetadataError(f'offered_qos_profiles should be a list, got {value!r}')
    return [from_dict(item) for item in value]


def read_metadata(folder: Path) -> BagSummary:
    """The summary a bag folder's metadata.yaml holds; MetadataError if it is not rosbag2's."""
    path = folder / METADATA_FILE
    try:
        info = yaml.safe_load(path.read_text())['rosbag2_bagfile_information']
        topics = [TopicSummary(
            name=t['topic_metadata']['name'], type=t['topic_metadata']['type'],
            offered_qos_profiles=_offers(t['topic_metadata'].get('offered_qos_profiles', [])),
            type_description_hash=t['topic_metadata'].get('type_description_hash', ''),
            message_count=int(t['message_count']),
            serialization_format=t['topic_metadata'].get('serialization_format', SERIALIZATION))
            for t in info.get('topics_with_message_count') or []]
        return BagSummary(
            relative_file_paths=list(info['relative_file_paths']),
            starting_time_ns=int(info['starting_time']['nanoseconds_since_epoch']),
            duration_ns=int(info['duration']['nanoseconds']), topics=topics,
            ros_distro=str(info.get('ros_distro') or ''),
            storage_identifier=str(info['storage_identifier']))
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError, QosFormatError) as error:
        raise MetadataError(f'{path}: not a rosbag2 metadata file ({error!r})') from error


def _seconds(ns: int) -> str:
    return f'{ns // 1_000_000_000}.{(ns // 1_000_000) % 1000:03d}'


def _time_point(ns: int) -> str:
    local = time.localtime(ns // 1_000_000_000)
    day = time.strftime('%b', local) + f' {local.tm_mday:2d} ' + time.strftime('%Y', local)
    clock = time.strftime('%H:%M:%S', local) + f'.{(ns // 1_000_000) % 1000:03d}'
    return f'{day} {clock} ({_seconds(ns)})'


def file_size(size: int) -> str:
    """1536 -> '1.5 KiB' (rosbag2's units)."""
    value, unit = float(size), 0
    units = ('B', 'KiB', 'MiB', 'GiB', 'TiB')
    while value >= 1024 and unit < len(units) - 1:
        value /= 1024
        unit += 1
    return f'{value:.0f} {units[unit]}' if unit == 0 else f'{value:.1f} {units[unit]}'


def _column(title: str, lines: Sequence[str]) -> list[str]:
    head = f'{title:<19}'
    if not lines:
        return [head.rstrip()]
    return [head + lines[0]] + [' ' * 19 + line for line in lines[1:]]


def format_info(summary: BagSummary, bag_size: int) -> str:
    """``ros2 bag info``'s text for a bag."""
    end = summary.starting_time_ns + summary.duration_ns
    topic_lines = [f'Topic: {t.name} | Type: {t.type} | Count: {t.message_count} | '
                   f'Serialization Format: {t.serialization_format}' for t in summary.topics]
    lines = [
        '',
        *_column('Files:', summary.relative_file_paths),
        *_column('Bag size:', [file_size(bag_size)]),
        *_column('Storage id:', [summary.storage_identifier]),
        *_column('ROS Distro:', [summary.ros_distro or 'unknown']),
        *_column('Duration:', [f'{_seconds(summary.duration_ns)}s']),
        *_column('Start:', [_time_point(summary.starting_time_ns)]),
        *_column('End:', [_time_point(end)]),
        *_column('Messages:', [str(summary.message_count)]),
        *_column('Topic information:', topic_lines),
    ]
    return '\n'.join(lines)
