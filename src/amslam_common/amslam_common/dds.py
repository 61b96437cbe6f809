"""Keep DDS on loopback: the Fast DDS profile every amslam process uses by default.

Fast DDS discovers peers by multicast on every interface unless told otherwise. amslam's default
profile (``config/fastdds_loopback.xml``) binds every socket to 127.0.0.1. Every node's ``main()``,
the ``ros2`` command, the orchestrator, the tests and the benchmarks call :func:`use_loopback`
before ``rclpy.init()``.

Opting out, for a real multi-host network: set ``AMSLAM_DDS_PROFILE`` to the path of your own
Fast DDS XML profile, or to ``system`` to keep Fast DDS's defaults (all interfaces, multicast).
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping
from pathlib import Path

PROFILE_ENV = 'AMSLAM_DDS_PROFILE'
SYSTEM = 'system'
_FASTDDS_VARS = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def loopback_profile() -> Path:
    """Path of the loopback-only Fast DDS profile shipped with amslam_bringup."""
    return Path(__file__).resolve().parent / 'config' / 'fastdds_loopback.xml'


def chosen_profile(env: MutableMapping[str, str] | None = None) -> Path | None:
    """The profile a process will use: the loopback one, the user's, or None for system."""
    env = os.environ if env is None else env
    choice = env.get(PROFILE_ENV, '').strip()
    if choice == SYSTEM:
        return None
    if not choice:
        return loopback_profile()
    path = Path(choice).expanduser()
    if not path.is_file():
        raise FileNotFoundError(f'{PROFILE_ENV}={choice}: no such Fast DDS profile')
    return path


def use_loopback(
    env: MutableMapping[str, str] | None = None, domain_id: int | None = None
) -> MutableMapping[str, str]:
    """Point Fast DDS at the chosen profile in ``env`` (default: this process's environment).

    Must run before the first ``rclpy.init()`` of the process. ``domain_id`` sets
    ``ROS_DOMAIN_ID`` (tests give each run its own). Returns ``env`` for chaining.
    """
    env = os.environ if env is None else env
    env['RMW_IMPLEMENTATION'] = 'rmw_fastrtps_cpp'
    profile = chosen_profile(env)
    if profile is not None:
        for name in _FASTDDS_VARS:
            env[name] = str(profile)
    if domain_id is not None:
        if not 0 <= domain_id <= 232:
            raise ValueError(f'ROS_DOMAIN_ID must be in [0, 232], got {domain_id}')
        env['ROS_DOMAIN_ID'] = str(domain_id)
    return env


def child_environment(domain_id: int | None = None) -> dict[str, str]:
    """A copy of this process's environment for a child process, loopback profile set."""
    env = dict(os.environ)
    use_loopback(env, domain_id)
    return env
