"""From the network's per-pixel maps to instances: connected components per type, cut at the
predicted boundaries, and a calibrated confidence per instance (NumPy and OpenCV, no torch).

For each instance class ``c`` present in the class map, the pixels of ``c`` that are not on a
predicted boundary are split into 4-connected components; the boundary pixels of ``c`` then join
the component they touch (a few dilation steps), and what is left (a component made only of
boundary pixels) becomes its own instance. Instances partition the pixels of their class.

An instance's confidence is a logistic function of its features (:data:`FEATURES`), fitted on
held-out train floor plans to the probability that the instance matches a ground-truth instance
of its type with IoU >= 0.5 (:func:`fit_calibration`): a confidence of 0.8 means about 8 in 10
such masks are right.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

FEATURES = ('mean_prob', 'low_prob_fraction', 'log_area', 'mean_boundary', 'is_small', 'bias')
"""Per-instance features: the mean top class probability over the mask, the fraction of its
pixels whose top probability is below 0.5, log(1 + area in model pixels), the mean boundary
probability, 1 for a small type, and a constant."""

JOIN_STEPS = 2
PRIOR_CALIBRATION = np.array([8.0, -2.0, 0.3, -2.0, 0.0, -6.0])
"""Weights used before a calibration is fitted (while choosing checkpoints): they rank
instances by mean probability and size, nothing more."""


@dataclass
class RawInstance:
    """One instance at the model's resolution, before confidence.

    Attributes:
        class_index: segmenter class.
        label: its index in the instance label image (1-based).
        area: pixels at the model's resolution.
        features: ``float32 [len(FEATURES)]``.
    """

    class_index: int
    label: int
    area: int
    features: np.ndarray


@dataclass
class InstanceMaps:
    """The instances of one frame: ``labels int32 [S, S]`` (0: no instance, k: instance k - 1)
    and the instances in label order."""

    labels: np.ndarray
    instances: list[RawInstance] = field(default_factory=list)


def _components(mask: np.ndarray, core: np.ndarray) -> tuple[int, np.ndarray]:
    """Components of ``core`` (4-connected), grown over the rest of ``mask``; ``(n, uint16
    labels)`` with 0 outside."""
    n, lab = cv2.connectedComponents(core.view(np.uint8), connectivity=4, ltype=cv2.CV_16U)
    lab = lab.astype(np.uint16)
    rest = mask & (lab == 0)
    kernel = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=np.uint8)
    for _ in range(JOIN_STEPS):
        if not rest.any() or n <= 1:
            break
        grown = cv2.dilate(lab, kernel)
        take = rest & (grown > 0)
        lab[take] = grown[take]
        rest &= ~take
    if rest.any():
        m, extra = cv2.connectedComponents(rest.view(np.uint8), connectivity=4,
                                           ltype=cv2.CV_16U)
        lab[rest] = extra[rest].astype(np.uint16) + np.uint16(n - 1)
        n += m - 1
    return n - 1, lab


def instances_from_maps(classes: np.ndarray, top_prob: np.ndarray, boundary: np.ndarray,
                        instance_classes: np.ndarray, small_classes: np.ndarray,
                        min_area: int = 2, boundary_threshold: float = 0.5) -> InstanceMaps:
    """Instances of one frame's maps.

    Args:
        classes: ``int [S, S]`` arg-max class of every pixel.
        top_prob: ``float32 [S, S]`` its probability.
        boundary: ``float32 [S, S]`` boundary probability.
        instance_classes: ``bool [C]``: classes reported as instances (not structure).
        small_classes: ``bool [C]``: small types (a calibration feature).
        min_area: smallest instance kept, model pixels.
        boundary_threshold: boundary probability that cuts.
    """
    size = classes.shape
    labels = np.zeros(size, dtype=np.int32)
    out: list[RawInstance] = []
    cut = boundary >= boundary_threshold
    present = np.flatnonzero(np.bincount(classes.ravel(), minlength=len(instance_classes))
                             >= min_area)
    for c in present:
        if not instance_classes[c]:
            continue
        mask = classes == c
        n, lab = _components(mask, mask & ~cut)
        if n == 0:
            continue
        flat = lab.ravel().astype(np.int64)
        area = np.bincount(flat, minlength=n + 1)[1:]
        psum = np.bincount(flat, weights=top_prob.ravel(), minlength=n + 1)[1:]
        low = np.bincount(flat, weights=(top_prob.ravel() < 0.5), minlength=n + 1)[1:]
        bsum = np.bincount(flat, weights=boundary.ravel(), minlength=n + 1)[1:]
        remap = np.zeros(n + 1, dtype=np.int32)
        for k in np.flatnonzero(area >= min_area):
            a = float(area[k])
            feats = np.array([psum[k] / a, low[k] / a, np.log1p(a), bsum[k] / a,
                              float(small_classes[c]), 1.0], dtype=np.float32)
            remap[k + 1] = len(out) + 1
            out.append(RawInstance(int(c), len(out) + 1, int(a), feats))
        labels[mask] = remap[lab[mask]]
    return InstanceMaps(labels, out)


def confidences(features: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``float [N]`` in [0, 1]: the logistic calibration of ``features [N, F]``."""
    z = np.asarray(features, dtype=np.float64) @ np.asarray(weights, dtype=np.float64)
    return np.asarray(1.0 / (1.0 + np.exp(-np.clip(z, -30.0, 30.0))))


def fit_calibration(features: np.ndarray, correct: np.ndarray, l2: float = 1e-4,
                    iterations: int = 200) -> np.ndarray:
    """Logistic-regression weights ``float [F]`` (Newton's method, a small L2 penalty) so that
    ``confidences(features, w)`` estimates P(correct)."""
    x = np.asarray(features, dtype=np.float64)
    y = np.asarray(correct, dtype=np.float64)
    w = np.zeros(x.shape[1])
    if len(y) == 0:
        return w
    for _ in range(iterations):
        p = 1.0 / (1.0 + np.exp(-np.clip(x @ w, -30.0, 30.0)))
        grad = x.T @ (p - y) / len(y) + l2 * w
        hess = (x * (p * (1 - p))[:, None]).T @ x / len(y) + l2 * np.eye(len(w))
        step = np.linalg.solve(hess, grad)
        w -= step
        if np.abs(step).max() < 1e-8:
            break
    return w


def resize_labels(labels: np.ndarray, height: int, width: int) -> np.ndarray:
    """``int32 [S, S] -> int32 [height, width]`` by nearest neighbour."""
    if labels.shape == (height, width):
        return labels
    return np.asarray(cv2.resize(labels, (width, height), interpolation=cv2.INTER_NEAREST))
