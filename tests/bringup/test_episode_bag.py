"""The episode's bag (recorder --record-dir): a probe node records a live peer into bag/."""

from __future__ import annotations

import sys
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from amslam_bringup.episode_bag import EpisodeBag
from amslam_bringup.recorder import replace_old_bag
from tests.support.processes import REPO, ros2, running

pytestmark = pytest.mark.graph


@pytest.fixture
def probe() -> Iterator[tuple[Any, Any]]:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    context = rclpy.Context()
    rclpy.init(context=context, args=[])
    node = rclpy.create_node('episode_bag_probe', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _spin_until(executor: Any, predicate: Any, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not predicate():
        executor.spin_once(timeout_sec=0.05)
    return predicate()


def test_episode_bag_records_the_graph_and_leaves_gt_images_out(
        probe: tuple[Any, Any], tmp_path: Path) -> None:
    node, executor = probe
    talker = [sys.executable, str(REPO / 'tests/support/talker.py')]
    with running(talker, tmp_path / 'talker.log'):
        bag = EpisodeBag(node, tmp_path / 'record' / 'bag', exclude=['/test/agent_state'])

        def images() -> int:
            return sum(t.message_count for t in bag.writer.summary().topics
                       if t.name == '/test/image')

        assert _spin_until(executor, lambda: images() >= 10, 30), \
            (tmp_path / 'talker.log').read_text()
        summary = bag.close()
    assert bag.close() == summary                        # a second close changes nothing
    (mcap_file,) = (tmp_path / 'record' / 'bag').glob('*.mcap')
    with mcap_file.open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        topics = Counter(c.topic for _, c, _, _ in reader.iter_decoded_messages())
    assert topics['/test/image'] >= 10 and '/test/agent_state' not in topics
    info = ros2('bag', 'info', str(tmp_path / 'record' / 'bag'))
    assert f"Topic: /test/image | Type: sensor_msgs/msg/Image | Count: {topics['/test/image']}" \
        in info.stdout


def test_an_old_bag_is_replaced_and_anything_else_kept(tmp_path: Path) -> None:
    old = tmp_path / 'bag'
    old.mkdir()
    (old / 'bag_0.mcap').write_bytes(b'old')
    (old / 'metadata.yaml').write_text('old')
    assert replace_old_bag(old) == old and not old.exists()
    old.mkdir()
    (old / 'notes.txt').write_text('mine')
    with pytest.raises(ValueError, match='not a bag'):
        replace_old_bag(old)
    assert (old / 'notes.txt').read_text() == 'mine'
