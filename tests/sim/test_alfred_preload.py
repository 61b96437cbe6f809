"""BackgroundPreload: the ALFRED data read in a thread; a reset can wait for it; errors kept."""

from __future__ import annotations

import threading
from typing import Any

from amslam_sim.alfred.replica import BackgroundPreload
from amslam_sim.errors import SimError


class SlowReplica:
    def __init__(self, fail: bool = False) -> None:
        self.release = threading.Event()
        self.fail = fail
        self.done = False

    def preload(self) -> None:
        self.release.wait(30)
        if self.fail:
            raise SimError('no data directory')
        self.done = True


def test_a_waiting_reset_sees_it_running_then_finished() -> None:
    replica = SlowReplica()
    preload = BackgroundPreload(replica).start()  # type: ignore[arg-type]
    assert preload.running and preload.running_for_s() >= 0.0
    replica.release.set()
    preload.wait()
    assert not preload.running and replica.done and preload.error == ''
    assert preload.seconds > 0.0


def test_a_failed_read_is_kept_for_the_reset_that_needs_it() -> None:
    replica: Any = SlowReplica(fail=True)
    replica.release.set()
    preload = BackgroundPreload(replica).start()
    preload.wait()
    assert preload.error == 'no data directory'
