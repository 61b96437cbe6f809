"""The rosbag2 MCAP core without a graph: QoS text, definitions, metadata, writer and reader."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from amslam_ros2cli.rosbag2 import qos
from amslam_ros2cli.rosbag2.definitions import SEPARATOR, dependencies, message_definition
from amslam_ros2cli.rosbag2.metadata import (
    BagSummary,
    MetadataError,
    TopicSummary,
    file_size,
    format_info,
    read_metadata,
    write_metadata,
)
from amslam_ros2cli.rosbag2.reader import BagReader, BagReadError
from amslam_ros2cli.rosbag2.writer import BagWriteError, BagWriter

LATCHED = qos.QosProfile(history='keep_last', depth=1, reliability='reliable',
                         durability='transient_local', deadline_ns=qos.INFINITE_NS)


def test_qos_yaml_is_rosbag2s_v9_shape_and_round_trips() -> None:
    text = qos.to_yaml([LATCHED])
    data = yaml.safe_load(text)
    assert data == [{
        'history': 'keep_last', 'depth': 1, 'reliability': 'reliable',
        'durability': 'transient_local', 'deadline': {'sec': 9223372036, 'nsec': 854775807},
        'lifespan': {'sec': 0, 'nsec': 0}, 'liveliness': 'system_default',
        'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
        'avoid_ros_namespace_conventions': False}]
    assert qos.from_yaml(text) == [LATCHED]
    assert qos.from_yaml('') == []


def test_qos_of_older_bags_uses_enum_numbers() -> None:
    old = ('- history: 1\n  depth: 5\n  reliability: 2\n  durability: 1\n'
           '  deadline: {sec: 0, nsec: 0}\n  lifespan: {sec: 0, nsec: 0}\n  liveliness: 1\n'
           '  liveliness_lease_duration: {sec: 0, nsec: 0}\n'
           '  avoid_ros_namespace_conventions: false\n')
    (profile,) = qos.from_yaml(old)
    assert (profile.history, profile.reliability, profile.durability, profile.liveliness) == (
        'keep_last', 'best_effort', 'transient_local', 'automatic')


@pytest.mark.parametrize('text, message', [
    ('{a: 1}', 'should be a list'),
    ('- history: sometimes', 'unknown policy'),
    ('- deadline: 5', r'\{sec, nsec\}'),
    ('[', 'not YAML'),
])
def test_bad_qos_text_is_a_clear_error(text: str, message: str) -> None:
    with pytest.raises(qos.QosFormatError, match=message):
        qos.from_yaml(text)


def test_qos_converts_to_and_from_rclpy() -> None:
    profile = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    ours = qos.from_rclpy(profile)
    assert (ours.depth, ours.reliability, ours.durability) == (1, 'reliable', 'transient_local')
    back = qos.to_rclpy(ours)
    assert (back.depth, back.reliability, back.durability) == (
        1, ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL)


def test_playback_keeps_a_common_offer_and_falls_back_on_mixed_ones() -> None:
    kept = qos.playback_profile([LATCHED, LATCHED])
    assert (kept.durability, kept.history, kept.depth) == ('transient_local', 'keep_last', 10)
    volatile = qos.QosProfile(durability='volatile')
    assert qos.playback_profile([LATCHED, volatile]) == qos.QosProfile()
    assert qos.playback_profile([]) == qos.QosProfile()


def test_definition_lists_each_dependency_once_after_the_type() -> None:
    text = message_definition('nav_msgs/msg/Odometry')
    names = [line[5:] for line in text.splitlines() if line.startswith('MSG: ')]
    assert len(names) == len(set(names))
    assert {'std_msgs/Header', 'builtin_interfaces/Time', 'geometry_msgs/Pose'} <= set(names)
    assert text.count(SEPARATOR) == len(names)
    assert dependencies('Header header\nint32 x  # a comment\nint32 K=3\nPoint[] p\n',
                        'geometry_msgs') == ['geometry_msgs/Header', 'geometry_msgs/Point']


def _write_bag(folder: Path) -> None:
    with BagWriter(folder) as writer:
        writer.add_topic('/chatter', 'std_msgs/msg/String', [LATCHED], 'RIHS01_ab')
        for k in range(3):
            writer.write('/chatter', serialize_message(String(data=f'hello {k}')),
                         1_000_000_000 + k * 500_000_000)


def test_writer_makes_a_rosbag2_folder_that_mcap_alone_decodes(tmp_path: Path) -> None:
    folder = tmp_path / 'bag'
    _write_bag(folder)
    assert sorted(p.name for p in folder.iterdir()) == ['bag_0.mcap', 'metadata.yaml']
    with (folder / 'bag_0.mcap').open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        decoded = [(ch.topic, schema.name, schema.encoding, msg.data)
                   for schema, ch, _, msg in reader.iter_decoded_messages()]
        channel = next(iter(reader.get_summary().channels.values()))
    assert decoded == [('/chatter', 'std_msgs/msg/String', 'ros2msg', f'hello {k}')
                       for k in range(3)]
    assert qos.from_yaml(channel.metadata['offered_qos_profiles']) == [LATCHED]
    assert channel.metadata['topic_type_hash'] == 'RIHS01_ab'
    info = yaml.safe_load((folder / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert (info['version'], info['storage_identifier'], info['message_count']) == (9, 'mcap', 3)
    assert info['duration'] == {'nanoseconds': 1_000_000_000}
    assert info['relative_file_paths'] == ['bag_0.mcap']
    topic = info['topics_with_message_count'][0]
    assert topic['message_count'] == 3
    assert topic['topic_metadata']['offered_qos_profiles'][0]['durability'] == 'transient_local'


def test_reader_summary_and_messages_agree_with_metadata(tmp_path: Path) -> None:
    _write_bag(tmp_path / 'bag')
    reader = BagReader(tmp_path / 'bag')
    summary = reader.summary()
    assert (summary.message_count, summary.duration_ns, summary.starting_time_ns) == (
        3, 1_000_000_000, 1_000_000_000)
    assert summary.topics[0].offered_qos_profiles == [LATCHED]
    assert read_metadata(tmp_path / 'bag').message_count == 3
    assert [m.log_time_ns for m in reader.messages()] == [
        1_000_000_000, 1_500_000_000, 2_000_000_000]
    (tmp_path / 'bag' / 'metadata.yaml').unlink()          # a recorder killed before closing
    assert BagReader(tmp_path / 'bag').summary().message_count == 3


def test_writer_refuses_an_existing_folder_and_unknown_topics(tmp_path: Path) -> None:
    (tmp_path / 'taken').mkdir()
    with pytest.raises(BagWriteError, match='already exists'):
        BagWriter(tmp_path / 'taken')
    with BagWriter(tmp_path / 'bag') as writer, pytest.raises(BagWriteError, match='Unknown'):
        writer.write('/nope', b'', 1)
    with pytest.raises(BagWriteError, match='closed'):
        writer.write('/nope', b'', 1)


def test_reader_errors_are_clear(tmp_path: Path) -> None:
    with pytest.raises(BagReadError, match='neither a bag folder'):
        BagReader(tmp_path / 'missing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagReadError, match=r'no \.mcap file'):
        BagReader(tmp_path / 'empty')
    (tmp_path / 'junk').mkdir()
    (tmp_path / 'junk' / 'x.mcap').write_bytes(b'not an mcap file at all')
    with pytest.raises(BagReadError):
        BagReader(tmp_path / 'junk').summary()
    (tmp_path / 'junk' / 'metadata.yaml').write_text('just: text\n')
    with pytest.raises(MetadataError, match='not a rosbag2 metadata file'):
        read_metadata(tmp_path / 'junk')


def test_info_text_has_ros2_bag_infos_shape() -> None:
    summary = BagSummary(['b_0.mcap'], 1_700_000_000_000_000_000, 2_345_000_000, [
        TopicSummary('/a', 'std_msgs/msg/String', message_count=2),
        TopicSummary('/b', 'sensor_msgs/msg/Image', message_count=5)])
    lines = format_info(summary, 3 * 1024 * 1024).splitlines()
    assert lines[1] == 'Files:             b_0.mcap'
    assert lines[2] == 'Bag size:          3.0 MiB'
    assert lines[3:5] == ['Storage id:        mcap', 'ROS Distro:        jazzy']
    assert lines[5] == 'Duration:          2.345s'
    assert lines[6].startswith('Start:             ') and lines[6].endswith(
        '(1700000000.000)')
    assert lines[8] == 'Messages:          7'
    assert lines[9] == ('Topic information: Topic: /a | Type: std_msgs/msg/String | Count: 2 | '
                        'Serialization Format: cdr')
    assert lines[10].startswith(' ' * 19 + 'Topic: /b')
    assert file_size(512) == '512 B'


def test_metadata_round_trips(tmp_path: Path) -> None:
    summary = BagSummary(['x_0.mcap'], 5, 10, [TopicSummary('/a', 'std_msgs/msg/String',
                                                            [LATCHED], 'RIHS01_00', 4)])
    write_metadata(tmp_path, summary)
    assert read_metadata(tmp_path) == summary


def test_a_cut_off_recording_is_read_up_to_the_cut(tmp_path: Path) -> None:
    folder = tmp_path / 'bag'
    with BagWriter(folder, compression='none') as writer:
        writer.add_topic('/chatter', 'std_msgs/msg/String')
        for k in range(200):
            writer.write('/chatter', serialize_message(String(data='x' * 10_000)), k)
    data = (folder / 'bag_0.mcap').read_bytes()
    (folder / 'bag_0.mcap').write_bytes(data[:len(data) * 3 // 4])   # killed mid-recording
    (folder / 'metadata.yaml').unlink()
    reader = BagReader(folder)
    summary = reader.summary()
    assert reader.truncated
    assert 0 < summary.message_count < 200
    assert len(list(reader.messages())) == summary.message_count
