"""ros2 bag record | info | play on a small live graph; the bag read back by mcap alone."""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from tests.support.processes import REPO, ros2, running, start, stop, wait_until
from tests.support.talker import known_image

pytestmark = pytest.mark.graph
TOPICS = ('/test/image', '/test/agent_state')


@pytest.fixture(scope='module')
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A bag of the talker's two topics (about 2.5 s); the talker is gone afterwards."""
    folder = tmp_path_factory.mktemp('bags') / 'talk'
    log = folder.parent / 'talker.log'
    with running([sys.executable, str(REPO / 'tests/support/talker.py')], log):
        assert wait_until(lambda: '/test/image' in ros2('topic', 'list').stdout, 30), \
            log.read_text()
        result = ros2('bag', 'record', '-o', str(folder), *TOPICS, '--max-duration', '2.5')
    assert result.returncode == 0, result.stderr
    for topic in TOPICS:
        assert f"Subscribed to topic '{topic}'" in result.stdout
    return folder


def _read_with_mcap_alone(folder: Path) -> tuple[list, dict]:
    (mcap_file,) = folder.glob('*.mcap')
    with mcap_file.open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        messages = [(schema, channel, decoded)
                    for schema, channel, _, decoded in reader.iter_decoded_messages()]
    return messages, {c.topic: c for c in summary.channels.values()}


def test_bag_opens_with_the_mcap_library_alone(bag: Path) -> None:
    messages, channels = _read_with_mcap_alone(bag)
    counts = Counter(channel.topic for _, channel, _ in messages)
    assert counts['/test/agent_state'] == 1 and counts['/test/image'] >= 10, counts
    schemas = {channel.topic: schema for schema, channel, _ in messages}
    assert schemas['/test/image'].name == 'sensor_msgs/msg/Image'
    assert {s.encoding for s in schemas.values()} == {'ros2msg'}
    assert {c.message_encoding for c in channels.values()} == {'cdr'}
    image = next(m for _, c, m in messages if c.topic == '/test/image')
    assert (image.height, image.width, image.encoding, image.header.frame_id) == (
        300, 300, 'rgb8', 'camera')
    pixels = np.frombuffer(bytes(image.data), np.uint8).reshape(300, 300, 3)
    assert np.array_equal(pixels, known_image(7))
    state = next(m for _, c, m in messages if c.topic == '/test/agent_state')
    assert (state.x, state.rotation, state.held_object_type) == (1.25, 90, 'Apple')
    latched = yaml.safe_load(channels['/test/agent_state'].metadata['offered_qos_profiles'])
    assert (latched[0]['reliability'], latched[0]['durability']) == ('reliable',
                                                                      'transient_local')
    assert channels['/test/image'].metadata['topic_type_hash'].startswith('RIHS01_')


def test_metadata_yaml_is_rosbag2s(bag: Path) -> None:
    messages, _ = _read_with_mcap_alone(bag)
    counts = Counter(channel.topic for _, channel, _ in messages)
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert (info['version'], info['storage_identifier'], info['ros_distro']) == (9, 'mcap',
                                                                                 'jazzy')
    assert info['relative_file_paths'] == ['talk_0.mcap']
    assert info['message_count'] == sum(counts.values())
    assert {t['topic_metadata']['name']: t['message_count']
            for t in info['topics_with_message_count']} == dict(counts)


def test_info_prints_duration_counts_and_types(bag: Path) -> None:
    messages, _ = _read_with_mcap_alone(bag)
    images = sum(1 for _, c, _ in messages if c.topic == '/test/image')
    out = ros2('bag', 'info', str(bag))
    assert out.returncode == 0, out.stderr
    assert 'Storage id:        mcap' in out.stdout
    assert f'Topic: /test/image | Type: sensor_msgs/msg/Image | Count: {images} | ' \
           'Serialization Format: cdr' in out.stdout
    duration = next(line for line in out.stdout.splitlines() if line.startswith('Duration:'))
    assert 1.0 < float(duration.split()[-1].rstrip('s')) < 3.0
    missing = ros2('bag', 'info', str(bag / 'nope'))
    assert missing.returncode == 1 and 'neither a bag folder' in missing.stderr


def test_play_republishes_every_message_with_the_recorded_qos(bag: Path,
                                                              tmp_path: Path) -> None:
    messages, _ = _read_with_mcap_alone(bag)
    images = sum(1 for _, c, _ in messages if c.topic == '/test/image')
    counter = [sys.executable, str(REPO / 'tests/ros2cli/counter.py')]
    image_log, state_log = tmp_path / 'images.log', tmp_path / 'state.log'
    image_sub = start([*counter, '/test/image', 'sensor_msgs/msg/Image'], image_log)
    state_sub = start([*counter, '/test/agent_state', 'amslam_msgs/msg/AgentState',
                       '--latched'], state_log)
    try:
        assert wait_until(lambda: 'subscribed' in image_log.read_text()
                          and 'subscribed' in state_log.read_text(), 30)
        played = ros2('bag', 'play', str(bag), '--rate', '2')
        assert played.returncode == 0, played.stderr
        assert f'Played {images + 1} messages on 2 topics' in played.stdout
        image_sub.wait(timeout=30)
        state_sub.wait(timeout=30)
    finally:
        stop(image_sub)
        stop(state_sub)
    assert f'got {images} ' in image_log.read_text(), image_log.read_text()
    assert 'got 1 ' in state_log.read_text()


def test_record_all_and_refusals(tmp_path: Path) -> None:
    log = tmp_path / 'talker.log'
    with running([sys.executable, str(REPO / 'tests/support/talker.py')], log):
        assert wait_until(lambda: '/test/image' in ros2('topic', 'list').stdout, 30)
        result = ros2('bag', 'record', '-a', '-o', str(tmp_path / 'all'), '--max-duration', '1.5')
    assert result.returncode == 0, result.stderr
    info = ros2('bag', 'info', str(tmp_path / 'all')).stdout
    assert 'Topic: /test/image |' in info and 'Topic: /test/agent_state |' in info
    again = ros2('bag', 'record', '-a', '-o', str(tmp_path / 'all'), '--max-duration', '1')
    assert again.returncode == 1 and 'already exists' in again.stderr
    nothing = ros2('bag', 'record', '-o', str(tmp_path / 'none'))
    assert nothing.returncode == 2 and 'at least one topic' in nothing.stderr


def test_record_stops_cleanly_on_sigint(tmp_path: Path) -> None:
    log = tmp_path / 'record.log'
    process = start([str(Path(sys.executable).parent / 'ros2'), 'bag', 'record', '-a', '-o',
                     str(tmp_path / 'cut')], log)
    try:
        assert wait_until(lambda: 'Recording to' in log.read_text(), 30)
    finally:
        stop(process)
    assert process.returncode == 0, log.read_text()
    assert (tmp_path / 'cut' / 'metadata.yaml').is_file()
