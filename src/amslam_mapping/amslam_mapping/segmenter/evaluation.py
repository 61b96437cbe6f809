"""Metrics of the segmenter on frames with ground-truth instance ids (NumPy only).

- **Mask AP at IoU 0.5** per type: predictions of the type over all frames ranked by confidence,
  a prediction is a true positive when its mask has IoU >= 0.5 with a ground-truth instance of its
  type (instances are disjoint, so at most one can match), AP is the area under the precision
  envelope (all-point interpolation, as PASCAL VOC since 2010). Ground-truth instances smaller
  than :data:`MIN_GT_AREA` model pixels are *ignored*: a prediction matching one counts neither
  way, and they are not counted as misses. AP50 is the mean over the types with ground truth,
  small and large types separately.
- **Semantic mIoU**: per-pixel IoU of the arg-max type for every type present in the ground
  truth (structure included, as the colour-only baseline counts it), and over large and small
  types.
- **Calibration**: the predictions' confidences in 10 equal bins: mean confidence, fraction
  correct, count; the expected calibration error ``sum_b n_b / N |acc_b - conf_b|``; and at
  ``tau`` (0.8) the precision and count of the masks at or above it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from amslam_common.progress import NullStream, Progress, TextSink

from .classes import CLASS_NAMES, INSTANCE_CLASSES, LARGE_CLASSES, N_CLASSES, SMALL_CLASSES
from .postprocess import FEATURES

if TYPE_CHECKING:
    from .data import Frames
    from .inference import Segmenter

MIN_GT_AREA = 4
"""Ground-truth instances below this many pixels (at 128 x 128: 20 pixels at 300 x 300) are
ignored regions."""
IOU_THRESHOLD = 0.5
TAU = 0.8


@dataclass
class FrameMatch:
    """The predictions of one frame against its ground truth.

    Attributes:
        classes: ``int [N]`` predicted classes; ``correct``: ``bool [N]`` IoU >= 0.5 with a
            ground-truth instance of the class; ``ignored``: ``bool [N]`` matched an ignored one.
        gt_classes: ``int [M]`` classes of the counted (not ignored) ground-truth instances.
    """

    classes: np.ndarray
    correct: np.ndarray
    ignored: np.ndarray
    gt_classes: np.ndarray


def match_frame(pred_labels: np.ndarray, pred_classes: np.ndarray, ids: np.ndarray,
                gt_class_map: np.ndarray) -> FrameMatch:
    """Match disjoint predictions to ground-truth instances.

    Args:
        pred_labels: ``int [S, S]``: 0 nothing, k prediction k - 1.
        pred_classes: ``int [N]`` class of each prediction.
        ids: ``int [S, S]`` ground-truth instance ids.
        gt_class_map: ``int [S, S]`` ground-truth class of every pixel.
    """
    n = len(pred_classes)
    uniq, first, inverse, gt_area = np.unique(ids.ravel(), return_index=True,
                                              return_inverse=True, return_counts=True)
    m = len(uniq)
    gt_cls = gt_class_map.ravel()[first].astype(np.int64)
    is_instance = np.zeros(N_CLASSES, dtype=bool)
    is_instance[list(INSTANCE_CLASSES)] = True
    counted = is_instance[gt_cls] & (gt_area >= MIN_GT_AREA)
    ignored_gt = is_instance[gt_cls] & (gt_area < MIN_GT_AREA)
    correct = np.zeros(n, dtype=bool)
    ignored = np.zeros(n, dtype=bool)
    if n:
        joint = np.bincount(pred_labels.ravel().astype(np.int64) * m + inverse.ravel(),
                            minlength=(n + 1) * m).reshape(n + 1, m)[1:]
        pred_area = joint.sum(axis=1)
        iou = joint / np.maximum(pred_area[:, None] + gt_area[None, :] - joint, 1)
        same = np.asarray(pred_classes)[:, None] == gt_cls[None, :]
        hit = (iou >= IOU_THRESHOLD) & same
        correct = (hit & counted[None, :]).any(axis=1)
        ignored = ~correct & (hit & ignored_gt[None, :]).any(axis=1)
    return FrameMatch(np.asarray(pred_classes, dtype=np.int64), correct, ignored,
                      gt_cls[counted])


def average_precision(confidence: np.ndarray, correct: np.ndarray, n_gt: int) -> float:
    """All-point interpolated AP of ranked predictions against ``n_gt`` instances."""
    if n_gt == 0:
        return float('nan')
    if len(confidence) == 0:
        return 0.0
    order = np.argsort(-np.asarray(confidence), kind='stable')
    tp = np.cumsum(np.asarray(correct)[order])
    fp = np.cumsum(~np.asarray(correct)[order])
    recall = np.concatenate([[0.0], tp / n_gt])
    precision = np.concatenate([[1.0], tp / np.maximum(tp + fp, 1)])
    envelope = np.maximum.accumulate(precision[::-1])[::-1]
    return float(np.sum((recall[1:] - recall[:-1]) * envelope[1:]))


@dataclass
class Accumulator:
    """Collects frames' matches, confidences and pixel confusions; :meth:`report` summarises."""

    confusion: np.ndarray = field(
        default_factory=lambda: np.zeros((N_CLASSES, N_CLASSES), dtype=np.int64))
    classes: list[np.ndarray] = field(default_factory=list)
    confidences: list[np.ndarray] = field(default_factory=list)
    correct: list[np.ndarray] = field(default_factory=list)
    features: list[np.ndarray] = field(default_factory=list)
    gt_counts: np.ndarray = field(default_factory=lambda: np.zeros(N_CLASSES, dtype=np.int64))
    frames: int = 0

    def add_pixels(self, gt_classes: np.ndarray, pred_classes: np.ndarray) -> None:
        """``int [...]`` ground-truth and predicted class of the same pixels."""
        flat = gt_classes.ravel().astype(np.int64) * N_CLASSES + pred_classes.ravel()
        self.confusion += np.bincount(flat, minlength=N_CLASSES ** 2).reshape(
            N_CLASSES, N_CLASSES)

    def add_match(self, match: FrameMatch, confidence: np.ndarray,
                  features: np.ndarray | None = None) -> None:
        keep = ~match.ignored
        self.classes.append(match.classes[keep])
        self.confidences.append(np.asarray(confidence, dtype=np.float64)[keep])
        self.correct.append(match.correct[keep])
        if features is not None:
            self.features.append(np.asarray(features)[keep])
        self.gt_counts += np.bincount(match.gt_classes, minlength=N_CLASSES)
        self.frames += 1

    def stacked(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All kept predictions: classes, confidences, correct."""
        def cat(parts: list[np.ndarray], dtype: Any) -> np.ndarray:
            return np.concatenate(parts) if parts else np.zeros(0, dtype=dtype)
        return (cat(self.classes, np.int64), cat(self.confidences, np.float64),
                cat(self.correct, bool))

    def report(self, bins: int = 10, tau: float = TAU) -> dict[str, Any]:
        classes, conf, correct = self.stacked()
        ap: dict[int, float] = {}
        for c in INSTANCE_CLASSES:
            if self.gt_counts[c] > 0:
                sel = classes == c
                ap[c] = average_precision(conf[sel], correct[sel], int(self.gt_counts[c]))
        iou = semantic_iou(self.confusion)
        per_type = {CLASS_NAMES[c]: {
            'ap50': _r(ap.get(c)), 'iou': _r(iou.get(c)), 'gt_instances': int(self.gt_counts[c]),
            'predictions': int((classes == c).sum()),
            'precision_at_tau': _r(_precision(correct[(classes == c) & (conf >= tau)]))}
            for c in range(N_CLASSES) if c in ap or c in iou}
        return {
            'frames': self.frames,
            'ap50': _mean([ap[c] for c in ap]),
            'ap50_large': _mean([ap[c] for c in ap if c in LARGE_CLASSES]),
            'ap50_small': _mean([ap[c] for c in ap if c in SMALL_CLASSES]),
            'ap_types': {'large': sum(c in LARGE_CLASSES for c in ap),
                         'small': sum(c in SMALL_CLASSES for c in ap)},
            'miou': _mean(list(iou.values())),
            'miou_large': _mean([v for c, v in iou.items() if c in LARGE_CLASSES]),
            'miou_small': _mean([v for c, v in iou.items() if c in SMALL_CLASSES]),
            'miou_types': len(iou),
            'pixel_accuracy': _r(float(np.trace(self.confusion) / max(self.confusion.sum(), 1))),
            'calibration': calibration_report(conf, correct, bins, tau),
            'per_type': dict(sorted(per_type.items(),
                                    key=lambda kv: -int(kv[1]['gt_instances'] or 0))),
        }


def semantic_iou(confusion: np.ndarray) -> dict[int, float]:
    """IoU of every class present in the ground truth (rows of ``confusion``)."""
    tp = np.diag(confusion).astype(np.float64)
    gt = confusion.sum(axis=1)
    pred = confusion.sum(axis=0)
    return {int(c): float(tp[c] / (gt[c] + pred[c] - tp[c])) for c in np.flatnonzero(gt)}


def calibration_report(conf: np.ndarray, correct: np.ndarray, bins: int = 10,
                       tau: float = TAU) -> dict[str, Any]:
    """Reliability-diagram data, ECE, and what ``tau`` selects."""
    edges = np.linspace(0.0, 1.0, bins + 1)
    which = np.clip(np.digitize(conf, edges[1:-1]), 0, bins - 1)
    rows = []
    ece = 0.0
    for b in range(bins):
        sel = which == b
        n = int(sel.sum())
        mean_conf = float(conf[sel].mean()) if n else None
        acc = float(correct[sel].mean()) if n else None
        if n and mean_conf is not None and acc is not None:
            ece += n / max(len(conf), 1) * abs(acc - mean_conf)
        rows.append({'low': round(float(edges[b]), 2), 'high': round(float(edges[b + 1]), 2),
                     'count': n, 'mean_confidence': _r(mean_conf), 'accuracy': _r(acc)})
    above = conf >= tau
    return {'bins': rows, 'ece': round(ece, 4), 'predictions': len(conf),
            'tau': tau, 'at_tau': {'count': int(above.sum()),
                                   'precision': _r(_precision(correct[above]))}}


def _precision(correct: Iterable[bool] | np.ndarray) -> float | None:
    arr = np.asarray(correct)
    return float(arr.mean()) if arr.size else None


def _mean(values: list[float]) -> float | None:
    vals = [v for v in values if v == v]
    return round(float(np.mean(vals)), 4) if vals else None


def _r(value: float | None) -> float | None:
    return None if value is None or value != value else round(float(value), 4)


def evaluate(segmenter: Segmenter, frames: Frames, batch: int = 32,
             stream: TextSink | None = None, label: str = 'evaluate') -> Accumulator:
    """Run ``segmenter`` over ``frames`` (with ids, at the model's size) and collect the
    matches, confidences, features and pixel confusions."""
    if frames.ids is None:
        raise ValueError('evaluation needs frames with instance ids (keep_ids=True)')
    acc = Accumulator()
    gt_classes = frames.classes
    bar = Progress(len(frames), label, stream=stream if stream is not None else NullStream())
    for start in range(0, len(frames), batch):
        stop = min(start + batch, len(frames))
        maps = segmenter.maps(frames.rgb[start:stop])
        for k in range(stop - start):
            found, conf = segmenter.instances(maps, k)
            acc.add_pixels(gt_classes[start + k], maps.classes[k])
            pred_classes = np.array([i.class_index for i in found.instances], dtype=np.int64)
            feats = np.array([i.features for i in found.instances],
                             dtype=np.float32).reshape(len(pred_classes), len(FEATURES))
            match = match_frame(found.labels, pred_classes, frames.ids[start + k],
                                gt_classes[start + k])
            acc.add_match(match, conf, feats)
        bar.update(stop - start)
    bar.close()
    return acc
