"""Plain data passed between the mapping cores: camera frames and instance detections."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class CameraFrame:
    """One camera observation.

    Attributes:
        horizon_deg: camera horizon when it was taken (deg, positive down, [-30, 60]).
        rgb: ``uint8 [H, W, 3]`` image (what learned models use), or None.
        depth_m: ``float32 [H, W]`` planar depth in metres (ground truth; oracles only), or None.
        instance_ids: ``int32 [H, W]`` instance ids (ground truth; oracles only), or None.
    """

    horizon_deg: int
    rgb: np.ndarray | None = None
    depth_m: np.ndarray | None = None
    instance_ids: np.ndarray | None = None


@dataclass
class Detection:
    """One instance prediction of a detector (Mask R-CNN or its oracle).

    Attributes:
        object_type: ALFRED type name (e.g. ``'Apple'``, ``'SinkBasin'``).
        mask: ``bool [H, W]`` instance mask.
        confidence: score in [0, 1].
        object_id: instance id string when known (oracles), else None.
        query: True for a type query's region (:meth:`~amslam_mapping.segmenter.inference.
            FrameAnalysis.sightings`): where the segmenter's probability of the type stands
            out, not an instance; its score is NOT calibrated like the instances'.
    """

    object_type: str
    mask: np.ndarray
    confidence: float
    object_id: str | None = None
    query: bool = False

    @property
    def area(self) -> int:
        """Mask area in pixels."""
        return int(np.count_nonzero(self.mask))
