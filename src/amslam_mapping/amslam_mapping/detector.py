"""Instance detector interface (the paper's pre-trained Mask R-CNN) and its ground-truth oracle."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any

import numpy as np

from amslam_common.registry import Registry
from amslam_common.vocabulary import STRUCTURE_TYPES

from .instance_table import IdTableEntry, parse_entry
from .observations import CameraFrame, Detection


class Detector(ABC):
    """Image -> instance detections ``(type, bool [H, W] mask, confidence)``.

    ``needs_ground_truth``: an ORACLE that reads ``frame.instance_ids`` and the instance table.
    """

    needs_ground_truth: bool = False

    def set_id_table(self, id_table: Mapping[int, IdTableEntry]) -> None:  # noqa: B027
        """The simulator's instance table of the step (only ORACLE detectors use it)."""

    @abstractmethod
    def detect(self, frame: CameraFrame) -> list[Detection]:
        """All instance predictions in ``frame`` (learned detectors read ``frame.rgb``)."""


DETECTORS: Registry[Detector] = Registry('detector')
"""The detectors by name; factories take the mapping node's parameters."""


class OracleDetector(Detector):
    """ORACLE detector: ground-truth instance masks from the simulator's id image, confidence 1.

    One detection per visible instance id found in ``id_table`` with at least ``min_area``
    pixels; structure types (Floor, Wall, ...) are skipped unless ``include_structure``.
    """

    needs_ground_truth = True

    def __init__(self, id_table: Mapping[int, IdTableEntry], min_area: int = 1,
                 include_structure: bool = False) -> None:
        self.min_area = min_area
        self.include_structure = include_structure
        self.set_id_table(id_table)

    def set_id_table(self, id_table: Mapping[int, IdTableEntry]) -> None:
        """Replace the instance table (e.g. after slicing created new instances)."""
        self._entries = {int(k): parse_entry(v) for k, v in id_table.items()}

    def detect(self, frame: CameraFrame) -> list[Detection]:
        if frame.instance_ids is None:
            raise ValueError('OracleDetector needs frame.instance_ids')
        ids = frame.instance_ids
        uniq, counts = np.unique(ids, return_counts=True)
        out: list[Detection] = []
        for uid, count in zip(uniq.tolist(), counts.tolist(), strict=True):
            entry = self._entries.get(int(uid))
            if entry is None or count < self.min_area:
                continue
            object_type, object_id = entry
            if object_type in STRUCTURE_TYPES and not self.include_structure:
                continue
            out.append(Detection(object_type, ids == uid, 1.0, object_id))
        return out


@DETECTORS.register('oracle', 'ORACLE: ground-truth instance masks, confidence 1')
def oracle_detector(settings: Any) -> Detector:
    return OracleDetector({})


DETECTORS.register_lazy('learned', 'amslam_mapping.segmenter.detector:from_parameters',
                        'the learned instance segmenter on the RGB image (checkpoint: '
                        "detector_checkpoint, '' = shipped)")
