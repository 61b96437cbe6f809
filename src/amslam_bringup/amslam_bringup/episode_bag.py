"""The episode's bag: the graph's topics into ``<record dir>/bag/`` (rosbag2, MCAP storage).

Opens with ``ros2 bag info`` / ``play`` (the project's or ROS's), Foxglove and the ``mcap`` CLI.
The recorder's probe node subscribes, as ``ros2 bag record`` would, to every topic that has a
publisher (checked every 0.1 s by a timer the episode's executor runs), except the
ground-truth images (``/sim/gt/depth``, ``/sim/gt/instance_ids``, ``/sim/gt/topdown``): they
would triple the bag and the simulator can render them again. The bag is finished by
:meth:`EpisodeBag.close` or, failing that, when the process exits.
"""

from __future__ import annotations

import atexit
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from amslam_ros2cli.rosbag2.metadata import BagSummary
from amslam_ros2cli.rosbag2.recording import TopicRecorder
from amslam_ros2cli.rosbag2.writer import BagWriter

POLL_S = 0.1
LEFT_OUT = ('/sim/gt/depth', '/sim/gt/instance_ids', '/sim/gt/topdown')


class EpisodeBag:
    """Records the graph's topics on ``probe`` into a new bag folder."""

    def __init__(self, probe: Any, folder: Path, exclude: Iterable[str] = LEFT_OUT) -> None:
        self.probe = probe
        self.writer = BagWriter(folder)
        self.recorder = TopicRecorder(probe, self.writer, topics=None, exclude=exclude,
                                      log=lambda _: None)
        self.recorder.poll()
        self._timer = probe.create_timer(POLL_S, self.recorder.poll)
        atexit.register(self.writer.close)

    @property
    def folder(self) -> Path:
        return self.writer.folder

    def close(self) -> BagSummary:
        """Stop recording and finish the bag (MCAP summary, metadata.yaml); again: no-op."""
        if not self.writer.closed:
            self.probe.destroy_timer(self._timer)    # False, harmless, once the node is gone
            self.recorder.stop()
        summary = self.writer.close()
        atexit.unregister(self.writer.close)
        return summary
