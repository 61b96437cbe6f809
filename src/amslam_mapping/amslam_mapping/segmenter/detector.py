"""The segmenter as the mapping node's ``learned`` detector (registered lazily in
:data:`amslam_mapping.detector.DETECTORS`, so torch loads only when it is chosen)."""

from __future__ import annotations

from typing import Any

from ..detector import Detector
from ..observations import CameraFrame, Detection
from .classes import INSTANCE_CLASSES
from .inference import Segmenter

SIGHTING_MIN_PIXELS = 4
"""A type-query sighting needs this many pixels at the segmenter's 128 px (about 22 at 300)."""


class LearnedDetector(Detector):
    """Instances from the RGB image alone (``needs_ground_truth = False``: the node then reads no
    depth, no instance ids and no instance table).

    With ``sighting_query > 0`` each frame also gives a type-query region
    (:meth:`~.inference.FrameAnalysis.sightings`, ``query=True``) for every object type whose
    probability reaches it: the store's sighting of a type the arg-max instances miss (their
    votes split between look-alike types, or no instance reaches the store's tau). For a
    large type it is the planner's fallback when the map has no sign of it.
    """

    needs_ground_truth = False

    def __init__(self, segmenter: Segmenter, sighting_query: float = 0.0,
                 sighting_min_pixels: int = SIGHTING_MIN_PIXELS) -> None:
        if not 0.0 <= sighting_query <= 1.0:
            raise ValueError(f'sighting_query must lie in [0, 1], got {sighting_query}')
        self.segmenter = segmenter
        self.sighting_query = sighting_query
        self.sighting_min_pixels = sighting_min_pixels
        self._classes = sorted(INSTANCE_CLASSES)

    def detect(self, frame: CameraFrame) -> list[Detection]:
        if frame.rgb is None:
            raise ValueError('the learned detector needs frame.rgb')
        if self.sighting_query <= 0.0:
            return self.segmenter.detect(frame.rgb)
        analysis = self.segmenter.analyse(frame.rgb)
        return [*analysis.detections,
                *analysis.sightings(self._classes, self.sighting_query,
                                    self.sighting_min_pixels)]


def from_parameters(settings: Any) -> Detector:
    """The factory of ``detector: learned``: ``settings.detector_checkpoint`` ('' = shipped),
    ``settings.detector_sighting_query`` (0 = instances only)."""
    return LearnedDetector(Segmenter.load(getattr(settings, 'detector_checkpoint', '') or None),
                           float(getattr(settings, 'detector_sighting_query', 0.0)))
