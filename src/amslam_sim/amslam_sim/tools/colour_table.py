"""A colour lookup table: the per-pixel classifier that knows nothing but a pixel's colour.

Each RGB colour is quantised to ``LEVELS_PER_CHANNEL`` levels per channel (32: bins of 8 values)
and each bin is assigned the object type that showed that colour most often on the fitting
frames; every pixel of a new frame is classified by its bin alone (bins never seen: no type,
always wrong). Its mean IoU over types says how much of the type a renderer gives away in colour.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

LEVELS_PER_CHANNEL = 32
N_BINS = LEVELS_PER_CHANNEL ** 3
UNSEEN = -1


def colour_bins(rgb: np.ndarray) -> np.ndarray:
    """int32 [H, W]: the quantised-colour bin of every pixel of an RGB uint8 [H, W, 3] image."""
    shift = 8 - (LEVELS_PER_CHANNEL.bit_length() - 1)
    q = (rgb >> shift).astype(np.int32)
    return (q[..., 0] * LEVELS_PER_CHANNEL + q[..., 1]) * LEVELS_PER_CHANNEL + q[..., 2]


@dataclass
class ColourCounts:
    """Pixel counts per (colour bin, type index): int64 [N_BINS, n_types], accumulated in
    batches of about ``batch_pixels`` pixels (one bincount per batch, not per frame)."""

    n_types: int
    batch_pixels: int = 1 << 22
    _counts: np.ndarray = field(init=False, repr=False)
    _pending: list[np.ndarray] = field(init=False, repr=False, default_factory=list)
    _pending_pixels: int = field(init=False, repr=False, default=0)

    def __post_init__(self) -> None:
        self._counts = np.zeros((N_BINS, self.n_types), dtype=np.int64)

    def add(self, rgb: np.ndarray, types: np.ndarray) -> None:
        """Count one frame: ``rgb`` uint8 [H, W, 3], ``types`` int [H, W] type indices."""
        self._pending.append(colour_bins(rgb).ravel().astype(np.int64) * self.n_types
                             + types.ravel())
        self._pending_pixels += types.size
        if self._pending_pixels >= self.batch_pixels:
            self._flush()

    def _flush(self) -> None:
        if self._pending:
            flat = np.concatenate(self._pending)
            self._counts += np.bincount(flat, minlength=N_BINS * self.n_types).reshape(
                N_BINS, self.n_types)
        self._pending, self._pending_pixels = [], 0

    @property
    def counts(self) -> np.ndarray:
        self._flush()
        return self._counts

    def table(self) -> np.ndarray:
        """int16 [N_BINS]: the most frequent type of each bin (UNSEEN where none was seen)."""
        counts = self.counts
        best = np.argmax(counts, axis=1).astype(np.int16)
        best[counts.sum(axis=1) == 0] = UNSEEN
        return best


def classify(table: np.ndarray, rgb: np.ndarray) -> np.ndarray:
    """int16 [H, W]: the table's type index for every pixel of ``rgb`` uint8 [H, W, 3]."""
    return table[colour_bins(rgb)]


@dataclass
class Confusion:
    """Pixel confusion counts int64 [n + 1, n + 1] (ground truth x prediction; the last index is
    'no type', the prediction of an unseen bin)."""

    n_types: int
    matrix: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.matrix = np.zeros((self.n_types + 1, self.n_types + 1), dtype=np.int64)

    def add(self, truth: np.ndarray, predicted: np.ndarray) -> None:
        """Count one frame's type indices (int [H, W] each; predicted UNSEEN = no type)."""
        n = self.n_types + 1
        pred = np.where(predicted < 0, self.n_types, predicted).astype(np.int64)
        idx = truth.ravel().astype(np.int64) * n + pred.ravel()
        self.matrix += np.bincount(idx, minlength=n * n).reshape(n, n)

    def iou(self) -> dict[int, float]:
        """Type index -> IoU, for every type present in the ground truth."""
        m = self.matrix
        tp = np.diag(m)[:-1]
        truth, pred = m.sum(axis=1)[:-1], m.sum(axis=0)[:-1]
        return {int(t): float(tp[t] / (truth[t] + pred[t] - tp[t]))
                for t in np.flatnonzero(truth > 0)}

    def pixel_accuracy(self) -> float:
        return float(np.trace(self.matrix) / max(1, self.matrix.sum()))
