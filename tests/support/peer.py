"""The test side of node tests: one rclpy node spun in a background thread, and node processes.

The session's loopback profile and ROS_DOMAIN_ID come from tests/conftest.py (inherited by the
node processes). Node processes run in their own session and are always stopped.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from tests.support.processes import ROS2, start, stop

STEP_QOS_DEPTH = 50


def qos(latched: bool = False, depth: int = 1) -> Any:
    """Step QoS, or latched QoS (``depth`` > 1 for recorders that must see every message)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    if latched:
        return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return QoSProfile(depth=STEP_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)


class Peer:
    """An in-test node: publishers, recorders, services and calls, spun by its own thread."""

    def __init__(self, name: str) -> None:
        import rclpy
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.context import Context
        from rclpy.executors import MultiThreadedExecutor

        self.context = Context()
        rclpy.init(args=[], context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.group = ReentrantCallbackGroup()
        self.executor = MultiThreadedExecutor(num_threads=3, context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def publisher(self, msg_type: Any, topic: str, latched: bool = False) -> Any:
        return self.node.create_publisher(msg_type, topic, qos(latched))

    @staticmethod
    def delivered(*publishers: Any, timeout_s: float = 10.0) -> None:
        """Wait until every reliable subscriber has acknowledged what was published (the
        messages are in the readers' queues), instead of sleeping for them to arrive."""
        from rclpy.duration import Duration

        for publisher in publishers:
            assert publisher.wait_for_all_acked(Duration(seconds=timeout_s)), (
                f'{publisher.topic_name}: not acknowledged within {timeout_s} s')

    def recorder(self, msg_type: Any, topic: str, latched: bool = False) -> list[Any]:
        """A list that every message of ``topic`` is appended to."""
        out: list[Any] = []

        def keep(msg: Any) -> None:
            with self.lock:
                out.append(msg)

        self.node.create_subscription(msg_type, topic, keep, qos(latched, STEP_QOS_DEPTH),
                                      callback_group=self.group)
        return out

    def subscribe(self, msg_type: Any, topic: str, callback: Callable[[Any], None],
                  latched: bool = False) -> None:
        self.node.create_subscription(msg_type, topic, callback, qos(latched),
                                      callback_group=self.group)

    def service(self, srv_type: Any, name: str, handler: Callable[[Any, Any], Any]) -> None:
        self.node.create_service(srv_type, name, handler, callback_group=self.group)

    def call(self, srv_type: Any, name: str, request: Any, timeout_s: float = 30.0) -> Any:
        client = self.node.create_client(srv_type, name, callback_group=self.group)
        try:
            assert client.wait_for_service(timeout_sec=timeout_s), f'{name} did not appear'
            future = client.call_async(request)
            deadline = time.monotonic() + timeout_s
            while not future.done():
                assert time.monotonic() < deadline, f'{name} did not answer in {timeout_s} s'
                time.sleep(0.002)
            return future.result()
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=5.0)


def wait_for(predicate: Callable[[], Any], timeout_s: float = 10.0, what: str = '') -> Any:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError(f'timed out after {timeout_s} s waiting for {what or predicate}')


def node_argv(package: str, executable: str, params: dict[str, Any] | None = None,
              name: str | None = None, remap: dict[str, str] | None = None) -> list[str]:
    argv = [ROS2, 'run', package, executable, '--ros-args']
    if name:
        argv += ['-r', f'__node:={name}']
    for old, new in (remap or {}).items():
        argv += ['-r', f'{old}:={new}']
    for key, value in (params or {}).items():
        text = ('true' if value else 'false') if isinstance(value, bool) else str(value)
        argv += ['-p', f'{key}:={text}']
    return argv


@contextlib.contextmanager
def node_process(log_dir: Path, package: str, executable: str,
                 params: dict[str, Any] | None = None, name: str | None = None,
                 remap: dict[str, str] | None = None) -> Iterator[Any]:
    """A node as a real process (ros2 run), stopped (and its group killed) on exit.

    ``remap`` renames topics/services (a second instance next to a module's first one).
    """
    log = log_dir / f'{name or executable}.log'
    process = start(node_argv(package, executable, params, name, remap), log)
    try:
        yield process
    finally:
        stop(process)


def alive_or_log(process: Any, log_dir: Path, name: str) -> str:
    """'' if the process runs, else its log (for assertion messages)."""
    if process.poll() is None:
        return ''
    path = log_dir / f'{name}.log'
    return path.read_text() if path.exists() else f'{name} exited {process.returncode}'


def services_up(peer: Peer, names: Sequence[str]) -> bool:
    known = {n for n, _ in peer.node.get_service_names_and_types()}
    return all(n in known for n in names)


HEARTBEAT_WRITER = """    <data_writer profile_name="amslam_test_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
"""


@contextlib.contextmanager
def fast_repair_profile(tmp_dir: Path) -> Iterator[None]:
    """Child processes get the loopback profile with a 50 ms writer heartbeat.

    With the shipped profile's default heartbeat (3 s), a sample lost in a burst (sim_node
    sends about 2 MB of images per step) is repaired only seconds later, so a lock-step loop
    stalls for ~3 s every few steps. Reported to the lead; no-op once the shipped profile sets
    a heartbeat period. Still loopback only.
    """
    import os

    from amslam_common.dds import loopback_profile

    text = loopback_profile().read_text()
    names = ('AMSLAM_DDS_PROFILE', 'FASTRTPS_DEFAULT_PROFILES_FILE',
             'FASTDDS_DEFAULT_PROFILES_FILE')
    saved = {n: os.environ.get(n) for n in names}
    if 'heartbeatPeriod' not in text:
        path = tmp_dir / 'fastdds_loopback_fast_repair.xml'
        path.write_text(text.replace('  </profiles>', HEARTBEAT_WRITER + '  </profiles>'))
        for n in names:  # every node's main() re-resolves the profile from AMSLAM_DDS_PROFILE
            os.environ[n] = str(path)
    try:
        yield
    finally:
        for n, v in saved.items():
            if v is None:
                os.environ.pop(n, None)
            else:
                os.environ[n] = v
