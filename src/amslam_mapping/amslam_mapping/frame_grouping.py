"""Grouping the frames of one (x, y, r) for the local predictor.

The zigzag augmentation shows each visited ``(x, y, r)`` at 3 horizons; the local predictor
consumes those frames together. :class:`PoseFrameGrouper` collects frames per map pose and hands
out a pose's group when the agent leaves it (or on :meth:`flush`).
"""

from __future__ import annotations

from collections.abc import Sequence

from amslam_common.map_frame import MapPose

from .local_predictor import MAX_FRAMES
from .observations import CameraFrame


class PoseFrameGrouper:
    """Collects the latest frame per horizon at the current pose (at most ``max_frames``).

    When more distinct horizons than ``max_frames`` are seen at one pose, the most recently
    observed ones are kept.
    """

    def __init__(self, max_frames: int = MAX_FRAMES) -> None:
        self.max_frames = max_frames
        self.pose: MapPose | None = None
        self._frames: dict[int, CameraFrame] = {}

    def add(self, map_pose: MapPose | Sequence[int], frame: CameraFrame
            ) -> tuple[MapPose, list[CameraFrame]] | None:
        """Add a frame taken at ``map_pose``.

        Returns ``(previous pose, its frames)`` when ``map_pose`` differs from the pose being
        collected (the previous group is complete), else None.
        """
        pose = MapPose(*(int(v) for v in map_pose))
        done = None
        if self.pose is not None and pose != self.pose:
            done = self.flush()
        self.pose = pose
        self._frames.pop(frame.horizon_deg, None)
        self._frames[frame.horizon_deg] = frame
        while len(self._frames) > self.max_frames:
            self._frames.pop(next(iter(self._frames)))
        return done

    def current(self) -> list[CameraFrame]:
        """Frames collected so far at the current pose (oldest first)."""
        return list(self._frames.values())

    def flush(self) -> tuple[MapPose, list[CameraFrame]] | None:
        """Hand out the current group and start empty (None if nothing was collected)."""
        if self.pose is None or not self._frames:
            return None
        out = (self.pose, list(self._frames.values()))
        self._frames = {}
        self.pose = None
        return out
