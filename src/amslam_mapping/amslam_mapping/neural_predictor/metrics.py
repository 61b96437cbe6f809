"""Patch and map metrics: per-channel IoU and navigable accuracy, pooled over samples.

Counts are summed over all samples first (a channel's IoU is its total intersection over its
total union), on every cell and on the cells some pixel saw. A channel with an empty union in
the whole set has no IoU (None) and is left out of the means.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from amslam_common.vocabulary import MAP_CHANNELS, NAVIGABLE_CHANNEL

THRESHOLD = 0.5
"""A cell is predicted to hold a channel when its confidence is above this."""


@dataclass
class IouCounts:
    """Per-channel intersection / union / truth cells and navigable agreement, summed."""

    intersection: np.ndarray = field(default_factory=lambda: np.zeros(len(MAP_CHANNELS)))
    union: np.ndarray = field(default_factory=lambda: np.zeros(len(MAP_CHANNELS)))
    truth: np.ndarray = field(default_factory=lambda: np.zeros(len(MAP_CHANNELS)))
    nav_correct: float = 0.0
    cells: float = 0.0

    def add(self, pred: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> None:
        """``pred``, ``truth`` bool [N, C, ...]; ``mask`` bool [N, ...] (the cells counted)."""
        m = mask[:, None]
        self.intersection += (pred & truth & m).sum(axis=tuple(range(2, pred.ndim))).sum(0)
        self.union += ((pred | truth) & m).sum(axis=tuple(range(2, pred.ndim))).sum(0)
        self.truth += (truth & m).sum(axis=tuple(range(2, pred.ndim))).sum(0)
        nav_ok = pred[:, NAVIGABLE_CHANNEL] == truth[:, NAVIGABLE_CHANNEL]
        self.nav_correct += float((nav_ok & mask).sum())
        self.cells += float(mask.sum())

    def summary(self) -> dict[str, Any]:
        iou = {name: (float(i / u) if u > 0 else None)
               for name, i, u in zip(MAP_CHANNELS, self.intersection, self.union, strict=True)}
        nav = MAP_CHANNELS[NAVIGABLE_CHANNEL]
        large = [v for k, v in iou.items() if k != nav and v is not None]
        every = [v for v in iou.values() if v is not None]
        return {
            'mean_iou_large': float(np.mean(large)) if large else None,
            'mean_iou_all_channels': float(np.mean(every)) if every else None,
            'navigable_iou': iou[MAP_CHANNELS[NAVIGABLE_CHANNEL]],
            'navigable_accuracy': self.nav_correct / self.cells if self.cells else None,
            'cells': int(self.cells),
            'iou': iou,
            'truth_cells': {n: int(t) for n, t in zip(MAP_CHANNELS, self.truth, strict=True)},
        }


class PatchMetrics:
    """Accumulates predicted patches against the ground truth, on all cells and seen cells."""

    def __init__(self, threshold: float = THRESHOLD) -> None:
        self.threshold = threshold
        self.all = IouCounts()
        self.seen = IouCounts()
        self.n = 0

    def add(self, confidence: np.ndarray, truth: np.ndarray, seen: np.ndarray) -> None:
        """``confidence float [N, 21, 10, 7]``, ``truth`` 0/1 ``[N, 21, 10, 7]``, ``seen bool
        [N, 10, 7]``."""
        pred = confidence > self.threshold
        t = truth.astype(bool)
        self.all.add(pred, t, np.ones(seen.shape, dtype=bool))
        self.seen.add(pred, t, seen.astype(bool))
        self.n += len(truth)

    def summary(self) -> dict[str, Any]:
        return {'groups': self.n, 'threshold': self.threshold,
                'all_cells': self.all.summary(), 'seen_cells': self.seen.summary()}


def selection_score(summary: dict[str, Any]) -> float:
    """The number checkpoints are chosen by: the mean IoU over all 21 channels on all cells."""
    value = summary['all_cells']['mean_iou_all_channels']
    return float(value) if value is not None else 0.0
