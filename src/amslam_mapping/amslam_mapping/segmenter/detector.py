"""The segmenter as the mapping node's ``learned`` detector (registered lazily in
:data:`amslam_mapping.detector.DETECTORS`, so torch loads only when it is chosen)."""

from __future__ import annotations

from typing import Any

from ..detector import Detector
from ..observations import CameraFrame, Detection
from .inference import Segmenter


class LearnedDetector(Detector):
    """Instances from the RGB image alone (``needs_ground_truth = False``: the node then reads no
    depth, no instance ids and no instance table)."""

    needs_ground_truth = False

    def __init__(self, segmenter: Segmenter) -> None:
        self.segmenter = segmenter

    def detect(self, frame: CameraFrame) -> list[Detection]:
        if frame.rgb is None:
            raise ValueError('the learned detector needs frame.rgb')
        return self.segmenter.detect(frame.rgb)


def from_parameters(settings: Any) -> Detector:
    """The factory of ``detector: learned``: ``settings.detector_checkpoint`` ('' = shipped)."""
    return LearnedDetector(Segmenter.load(getattr(settings, 'detector_checkpoint', '') or None))
