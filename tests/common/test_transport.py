"""Messages between processes: an image crosses bit-exact, DDS stays on loopback."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.support.processes import REPO, running, wait_until
from tests.support.talker import known_image

pytestmark = pytest.mark.graph

RECEIVER = '''
import hashlib, sys
from amslam_common.dds import use_loopback
use_loopback()
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
rclpy.init()
node = rclpy.create_node('receiver')
got = []
node.create_subscription(Image, '/test/image', got.append,
                         QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
while not got:
    rclpy.spin_once(node, timeout_sec=0.1)
msg = got[0]
print(msg.height, msg.width, msg.encoding, msg.step, hashlib.sha256(bytes(msg.data)).hexdigest())
'''


def test_image_crosses_a_topic_bit_exact(tmp_path: Path) -> None:
    with running([sys.executable, str(REPO / 'tests/support/talker.py'), '--seed', '11'],
                 tmp_path / 'talker.log'):
        out = subprocess.run([sys.executable, '-c', RECEIVER], capture_output=True, text=True,
                             timeout=60, cwd=REPO)
    height, width, encoding, step, digest = out.stdout.split()
    expected = known_image(11)
    assert (int(height), int(width), encoding, int(step)) == (300, 300, 'rgb8', 900)
    assert digest == hashlib.sha256(expected.tobytes()).hexdigest()


def _sockets_of(pid: int) -> list[str]:
    """Local addresses of the UDP/TCP sockets a process holds (from ss)."""
    out = subprocess.run(['ss', '-uantpH'], capture_output=True, text=True).stdout
    found = []
    for line in out.splitlines():
        if f'pid={pid},' in line:
            fields = line.split()
            found.append(fields[4] if fields[0] in ('udp', 'tcp') else fields[3])
    return found


@pytest.mark.skipif(subprocess.run(['which', 'ss'], capture_output=True).returncode != 0,
                    reason='ss (iproute2) is not installed')
def test_every_dds_socket_is_bound_to_loopback(tmp_path: Path) -> None:
    with running([sys.executable, str(REPO / 'tests/support/talker.py')],
                 tmp_path / 'talker.log') as process:
        assert wait_until(lambda: len(_sockets_of(process.pid)) >= 2, 30)
        addresses = _sockets_of(process.pid)
    assert addresses
    assert all(a.startswith('127.0.0.1:') for a in addresses), addresses


def test_each_run_has_its_own_domain_and_the_profile() -> None:
    assert 1 <= int(os.environ['ROS_DOMAIN_ID']) <= 200
    profile = Path(os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'])
    assert profile.name == 'fastdds_loopback.xml' and profile.is_file()
    assert '127.0.0.1' in profile.read_text()


def test_known_image_is_not_trivial() -> None:
    assert np.unique(known_image(11)).size > 200
