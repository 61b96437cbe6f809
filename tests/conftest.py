"""Session-wide test set-up: DDS on loopback with a ROS_DOMAIN_ID of this run's own.

Set before anything imports rclpy, and inherited by every process the tests start.
"""

from __future__ import annotations

import os
import random

from amslam_common.dds import use_loopback

_DOMAIN = int(os.environ.get('AMSLAM_TEST_DOMAIN_ID', random.SystemRandom().randint(1, 200)))
use_loopback(domain_id=_DOMAIN)
os.environ.setdefault('PYTHONUNBUFFERED', '1')
