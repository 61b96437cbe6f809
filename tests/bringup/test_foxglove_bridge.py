"""The Foxglove bridge as a real process: a WebSocket client subscribes and receives frames.

foxglove-sdk 0.30 speaks the Foxglove WebSocket protocol under the subprotocol name
``foxglove.sdk.v1`` (the messages of ``foxglove.websocket.v1``, renamed; current Foxglove
accepts both, the SDK's server only the new name).
"""

from __future__ import annotations

import asyncio
import json
import re
import struct
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import websockets

from tests.support.processes import ROS2, running, wait_until
from tests.support.talker import known_image

pytestmark = pytest.mark.graph
SUBPROTOCOL = 'foxglove.sdk.v1'
MESSAGE_DATA = 0x01


@pytest.fixture(scope='module')
def bridge(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[int, Path]]:
    logs = tmp_path_factory.mktemp('foxglove')
    peer = [sys.executable, '-m', 'tests.bringup.foxglove_peer', '--seed', '11']
    bridge = [ROS2, 'run', 'amslam_bringup', 'foxglove_bridge', '--ros-args', '-p', 'port:=0']
    with running(peer, logs / 'peer.log'), running(bridge, logs / 'bridge.log') as process:
        pattern = re.compile(r'serving on ws://127\.0\.0\.1:(\d+)')
        assert wait_until(lambda: pattern.search((logs / 'bridge.log').read_text()), 30), \
            (logs / 'bridge.log').read_text()
        assert process.poll() is None
        yield int(pattern.search((logs / 'bridge.log').read_text()).group(1)), logs


Wanted = dict[str, bytes]
"""topic -> bytes its payload must contain (b'' = any message)."""


async def _receive(port: int, wanted: Wanted, until: float, frames: int = 1) -> dict[str, bytes]:
    """Subscribe to the wanted topics; for each, the first payload that contains its bytes
    (staying subscribed until each topic had ``frames`` such payloads)."""
    url = f'ws://127.0.0.1:{port}'
    got: dict[str, bytes] = {}
    seen = dict.fromkeys(wanted, 0)
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], proxy=None,
                                  max_size=None) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        channels: dict[str, int] = {}
        while not set(wanted) <= set(channels):
            message = json.loads(await asyncio.wait_for(ws.recv(), until - time.monotonic()))
            if message['op'] == 'advertise':
                channels.update({c['topic']: c['id'] for c in message['channels']})
        subscriptions = dict(enumerate(wanted, 1))
        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': k, 'channelId': channels[t]} for k, t in subscriptions.items()]}))
        while min(seen.values()) < frames:
            try:
                frame = await asyncio.wait_for(ws.recv(), until - time.monotonic())
            except TimeoutError:
                raise AssertionError(f'matching payloads per topic: {seen}') from None
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                _, sub_id, _ = struct.unpack_from('<BIQ', frame)
                topic = subscriptions[sub_id]
                if wanted[topic] in frame[13:]:
                    got.setdefault(topic, frame[13:])
                    seen[topic] += 1
    return got


def _within(port: int, wanted: Wanted, seconds: float = 20.0, frames: int = 1
            ) -> dict[str, bytes]:
    return asyncio.run(_receive(port, wanted, time.monotonic() + seconds, frames))


def test_client_receives_a_camera_frame(bridge: tuple[int, Path]) -> None:
    port, _ = bridge
    frame = _within(port, {'/camera/image_raw': b''})['/camera/image_raw']
    assert known_image(11).tobytes() in frame          # the pixels, as the peer sent them
    assert b'rgb8' in frame and b'camera' in frame


def test_late_client_gets_the_map_picture_waypoints_and_forwarded_map(
        bridge: tuple[int, Path]) -> None:
    port, _ = bridge
    got = _within(port, {'/amslam/semantic_map/image': b'\x89PNG', '/map': b'',
                         '/tf': b'\x03map\x1a\x04odom',     # map -> odom, from the start pose
                         '/amslam/waypoints': b'1 object_map'})
    assert len(got['/map']) > 37 * 37                  # CDR OccupancyGrid, forwarded as is


def test_bound_to_loopback_and_survives_garbage(bridge: tuple[int, Path]) -> None:
    port, logs = bridge
    listening = [line.split()[1] for line in Path('/proc/net/tcp').read_text().splitlines()[1:]
                 if line.split()[3] == '0A']
    assert f'0100007F:{port:04X}' in listening
    _within(port, {'/camera/image_raw': b''}, frames=8)   # the peer spoils every fifth image
    assert wait_until(lambda: 'camera image not shown' in (logs / 'bridge.log').read_text(), 10)
    frame = _within(port, {'/camera/image_raw': b''})['/camera/image_raw']
    assert known_image(11).tobytes() in frame


def test_a_taken_port_is_a_clear_error(bridge: tuple[int, Path]) -> None:
    port, _ = bridge
    second = subprocess.run([ROS2, 'run', 'amslam_bringup', 'foxglove_bridge', '--ros-args',
                             '-p', f'port:={port}'], capture_output=True, text=True, timeout=60)
    assert second.returncode == 1
    assert f'cannot serve on ws://127.0.0.1:{port}' in second.stderr
