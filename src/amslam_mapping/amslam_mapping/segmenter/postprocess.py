"""From the network's per-pixel maps to instances: connected components per type, cut at the
predicted boundaries, and a calibrated confidence per instance (NumPy and OpenCV, no torch).

For each instance class ``c`` present in the class map, the pixels of ``c`` that are not on a
predicted boundary are split into 4-connected components; the boundary pixels of ``c`` then join
the component they touch (a few dilation steps), and what is left (a component made only of
boundary pixels) becomes its own instance. Instances partition the pixels of their class.

An instance's confidence is a logistic function of its features (:data:`FEATURES`), one for
the large and one for the small types, fitted on held-out train floor plans to the probability
that the instance matches a ground-truth instance of its type with IoU >= 0.5
(:func:`fit_calibration`): a confidence of 0.8 means about 8 in 10 such masks are right.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

FEATURES = ('mean_prob', 'low_prob_fraction', 'log_area', 'mean_boundary', 'is_small', 'bias',
            'log_area_sq', 'prob_x_log_area', 'fill', 'abs_log_aspect', 'touches_border')
"""Per-instance features: the mean top class probability over the mask, the fraction of its
pixels whose top probability is below 0.5, log(1 + area in model pixels), the mean boundary
probability, 1 for a small type, a constant, log-area squared, mean probability times log-area,
the fraction of its bounding box it fills, |log(width / height)| of that box, and 1 when the box
touches the frame's edge. The shape terms separate one door or drawer front (a filled
rectangle) from several merged into one mask, which the mean probability does not."""
SMALL_FEATURE = FEATURES.index('is_small')

JOIN_STEPS = 2
PRIOR_CALIBRATION = np.tile(np.array([8.0, -2.0, 0.3, -2.0, 0.0, -6.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
                            (2, 1))
"""Weights used before a calibration is fitted (while choosing checkpoints): they rank
instances by mean probability and size, nothing more. Row 0: large types, row 1: small."""
MIN_GROUP_SAMPLES = 50
"""A group (large or small types) with fewer masks, or with none right or none wrong, takes the
weights fitted on all masks."""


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
    flat_prob, flat_boundary = top_prob.ravel(), boundary.ravel()
    present = np.flatnonzero(np.bincount(classes.ravel(), minlength=len(instance_classes))
                             >= min_area)
    for c in present:
        if not instance_classes[c]:
            continue
        mask = classes == c
        n, lab = _components(mask, mask & ~cut)
        if n == 0:
            continue
        # only the class's own pixels (every one of them has a label 1..n)
        where = np.flatnonzero(mask.ravel())
        flat = lab.ravel()[where].astype(np.int64)
        prob = flat_prob[where]
        area = np.bincount(flat, minlength=n + 1)[1:]
        psum = np.bincount(flat, weights=prob, minlength=n + 1)[1:]
        low = np.bincount(flat, weights=(prob < 0.5), minlength=n + 1)[1:]
        bsum = np.bincount(flat, weights=flat_boundary[where], minlength=n + 1)[1:]
        boxes = _boxes(flat, where, size[1], n)
        remap = np.zeros(n + 1, dtype=np.int32)
        for k in np.flatnonzero(area >= min_area):
            a = float(area[k])
            feats = shape_features(psum[k] / a, low[k] / a, a, bsum[k] / a,
                                   bool(small_classes[c]), boxes[k], size)
            remap[k + 1] = len(out) + 1
            out.append(RawInstance(int(c), len(out) + 1, int(a), feats))
        labels[mask] = remap[lab[mask]]
    return InstanceMaps(labels, out)


def _boxes(labels: np.ndarray, where: np.ndarray, width: int, n: int) -> np.ndarray:
    """``int [n, 4]``: (row min, row max, col min, col max) of the labels 1..n of the pixels at
    the flat indices ``where`` (ascending) of an image ``width`` wide; ``[0, -1, 0, -1]`` for a
    label without pixels."""
    rows, cols = np.divmod(where, width)
    order = np.argsort(labels, kind='stable')   # rows ascend within a label
    ranked = labels[order]
    starts = np.flatnonzero(np.r_[True, ranked[1:] != ranked[:-1]])
    ends = np.r_[starts[1:], len(ranked)] - 1
    out = np.tile(np.array([0, -1, 0, -1], dtype=np.int64), (n, 1))
    which = ranked[starts] - 1
    out[which, 0] = rows[order[starts]]
    out[which, 1] = rows[order[ends]]
    out[which, 2] = np.minimum.reduceat(cols[order], starts)
    out[which, 3] = np.maximum.reduceat(cols[order], starts)
    return out


def shape_features(mean_prob: float, low_fraction: float, area: float, mean_boundary: float,
                   small: bool, box: np.ndarray, size: tuple[int, ...]) -> np.ndarray:
    """``float32 [len(FEATURES)]`` of one instance of ``area`` pixels whose bounding box is
    ``box`` (row min, row max, col min, col max) in a frame of ``size`` (rows, cols)."""
    log_area = float(np.log1p(area))
    height, width = float(box[1] - box[0] + 1), float(box[3] - box[2] + 1)
    border = box[0] == 0 or box[2] == 0 or box[1] == size[0] - 1 or box[3] == size[1] - 1
    return np.array([mean_prob, low_fraction, log_area, mean_boundary, float(small), 1.0,
                     log_area ** 2, mean_prob * log_area, area / (height * width),
                     abs(np.log(width / height)), float(border)], dtype=np.float32)


def confidences(features: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``float [N]`` in [0, 1]: the logistic calibration of ``features [N, F]`` with the
    ``weights [2, F]`` row of each instance's group (0 large, 1 small: its ``is_small``)."""
    x = np.asarray(features, dtype=np.float64).reshape(-1, len(FEATURES))
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (2, len(FEATURES)):
        raise ValueError(f'calibration weights of shape {w.shape}, expected '
                         f'{(2, len(FEATURES))} (one row of {FEATURES} per group)')
    rows = w[(x[:, SMALL_FEATURE] > 0.5).astype(np.int64)]
    z = np.einsum('nf,nf->n', x, rows)
    return np.asarray(1.0 / (1.0 + np.exp(-np.clip(z, -30.0, 30.0))))


def fit_logistic(features: np.ndarray, correct: np.ndarray, l2: float = 1e-4,
                 iterations: int = 200) -> np.ndarray:
    """Logistic-regression weights ``float [F]`` (Newton's method, a small L2 penalty)."""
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


def fit_calibration(features: np.ndarray, correct: np.ndarray, l2: float = 1e-4
                    ) -> np.ndarray:
    """``float [2, F]``: a logistic calibration per group (large, small types), so that
    ``confidences(features, w)`` estimates P(correct); a group with too few masks
    (:data:`MIN_GROUP_SAMPLES`) or only one outcome takes the weights of all masks."""
    x = np.asarray(features, dtype=np.float64).reshape(-1, len(FEATURES))
    y = np.asarray(correct, dtype=bool)
    pooled = fit_logistic(x, y, l2)
    out = np.tile(pooled, (2, 1))
    small = x[:, SMALL_FEATURE] > 0.5
    within = x.copy()
    within[:, SMALL_FEATURE] = 0.0  # constant within a group: the bias carries it
    for row, sel in ((0, ~small), (1, small)):
        if sel.sum() >= MIN_GROUP_SAMPLES and 0 < y[sel].sum() < sel.sum():
            out[row] = fit_logistic(within[sel], y[sel], l2)
    return out


def resize_labels(labels: np.ndarray, height: int, width: int) -> np.ndarray:
    """``int32 [S, S] -> int32 [height, width]`` by nearest neighbour."""
    if labels.shape == (height, width):
        return labels
    return np.asarray(cv2.resize(labels, (width, height), interpolation=cv2.INTER_NEAREST))
