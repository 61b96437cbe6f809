"""The affordance-aware semantic map: max-pooled local patches and navigable post-processing.

The map is ``G x G x (N_large + 1)`` (stored channel-first, ``float32 [21, 37, 37]``) in the map
frame (start pose at ``(18, 18)`` facing up). Each :meth:`SemanticMap.update` places one
egocentric local patch ``[21, 10, 7]`` at the agent's map pose (rotation + translation, by the
spatial transformer or its exact integer equivalent) and max-pools it into the map.

**The agreement rule** (not in the paper; off by default, :class:`MapAgreement`). Max-pooling
suits the oracle's 0/1 patches, where a cell is either seen as something or not. A learned
patch is a guess at every cell, and under max-pooling one confident wrong guess stays for the
whole episode: a wall cell predicted navigable once is navigable for good, a Sofa guessed once
in a kitchen is "on the map". With the rule, the map also keeps the mean of all the patches
that covered each cell, and a cell keeps its max-pooled confidence only where that mean reaches
the channel's agreement threshold; elsewhere it takes the mean (the observations disagree). On
the local-map CNN's validation floor plans (16 explorations driven by the neural map, see
docs/neural_slam.md) a navigable agreement of 0.5 cut the false navigable cells after the
paper's post-processing from 15.4 to 7.8 % (recall 0.81 -> 0.76), and an object agreement of
0.2 the large types "on the map" (>= 0.5) that are not in the scene from 45 to 16 %.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from amslam_common.map_frame import GRID_SIZE, MapPose
from amslam_common.vocabulary import LARGE_TYPES, NAVIGABLE_CHANNEL, is_large, map_channel

from .errors import NotObservedError, UnknownClassError
from .local_predictor import LOCAL_ANCHOR, LOCAL_DEPTH, LOCAL_WIDTH, N_MAP_CHANNELS
from .spatial_transformer import aggregate_integer, aggregate_stn, patch_to_map_cells

_OBJECT_CHANNELS = slice(0, len(LARGE_TYPES))
NAV_STRICT_THRESHOLD = 0.95
"""Map A of the post-processing: a cell is navigable when its confidence exceeds this."""
NAV_NEIGHBOUR_THRESHOLD = 0.5
"""Map B: a neighbour counts as navigable when its confidence exceeds this."""
NAV_MIN_NEIGHBOURS = 3
"""Map B: at least this many of the 4 neighbours (L1 distance 1) must be navigable."""


@dataclass(frozen=True)
class MapAgreement:
    """The agreement rule's thresholds (module docstring); 0 = the paper's max-pooling alone.

    Attributes:
        navigable: the mean navigable confidence a cell needs to keep its max-pooled one.
        objects: the same for the 20 large-type channels.
    """

    navigable: float = 0.0
    objects: float = 0.0

    def __post_init__(self) -> None:
        for name in ('navigable', 'objects'):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f'map agreement {name} must lie in [0, 1], got {value}')

    @property
    def active(self) -> bool:
        return self.navigable > 0.0 or self.objects > 0.0


MAX_POOLING = MapAgreement()
"""The paper's aggregation: max-pooling alone."""


def postprocess_navigable(conf: np.ndarray, strict: float = NAV_STRICT_THRESHOLD,
                          loose: float = NAV_NEIGHBOUR_THRESHOLD,
                          min_neighbours: int = NAV_MIN_NEIGHBOURS) -> np.ndarray:
    """The paper's navigable post-processing of a ``[H, W]`` confidence map -> ``bool [H, W]``.

    ``A = conf > strict``; ``B = (number of 4-neighbours with conf > loose) >= min_neighbours``
    (neighbours outside the map count as not navigable); result ``A and B``.
    """
    conf = np.asarray(conf)
    a = conf > strict
    loose_nav = np.pad(conf > loose, 1, constant_values=False).astype(np.int8)
    neighbours = (loose_nav[:-2, 1:-1] + loose_nav[2:, 1:-1]
                  + loose_nav[1:-1, :-2] + loose_nav[1:-1, 2:])
    return a & (neighbours >= min_neighbours)


class SemanticMap:
    """Accumulator of the semantic map ``float32 [21, G, G]`` (channels: LARGE_TYPES, navigable).

    Args:
        size: G (37).
        backend: ``'integer'`` (exact index placement, default, fast) or ``'stn'`` (torch
            ``affine_grid``/``grid_sample``); both give identical maps (tests/mapping).
        patch_mask: optional ``bool [10, 7]`` field-of-view mask applied to every patch (the
            paper's hard-coded binary map; the default all-ones keeps the whole 10 x 7 patch).
        agreement: the agreement rule (module docstring); the default is max-pooling alone.
    """

    def __init__(self, size: int = GRID_SIZE, backend: str = 'integer',
                 patch_mask: np.ndarray | None = None,
                 agreement: MapAgreement = MAX_POOLING) -> None:
        if backend not in ('integer', 'stn'):
            raise ValueError(f"backend must be 'integer' or 'stn', got {backend!r}")
        self.size = size
        self.backend = backend
        self.patch_mask = (np.ones((LOCAL_DEPTH, LOCAL_WIDTH), dtype=bool) if patch_mask is None
                           else np.asarray(patch_mask, dtype=bool))
        self._conf = np.zeros((N_MAP_CHANNELS, size, size), dtype=np.float32)
        self.agreement = agreement
        # the agreement rule's running sums (only kept when the rule is on)
        self._sum = np.zeros_like(self._conf) if agreement.active else None
        self._count = np.zeros((size, size), dtype=np.float32) if agreement.active else None
        self._combined: np.ndarray | None = None
        self.n_updates = 0

    def reset(self) -> None:
        """Clear the map (new episode)."""
        self._conf[:] = 0.0
        if self._sum is not None and self._count is not None:
            self._sum[:] = 0.0
            self._count[:] = 0.0
        self._combined = None
        self.n_updates = 0

    def update(self, map_pose: MapPose | Sequence[int], patch: np.ndarray) -> None:
        """Max-pool one local patch ``[21, 10, 7]`` (in [0, 1]) taken at ``map_pose``."""
        patch = np.asarray(patch, dtype=np.float32)
        if patch.shape != (N_MAP_CHANNELS, LOCAL_DEPTH, LOCAL_WIDTH):
            raise ValueError(f'patch must be [21, 10, 7], got {patch.shape}')
        if np.any(patch < 0) or np.any(patch > 1) or not np.isfinite(patch).all():
            raise ValueError('patch confidences must lie in [0, 1]')
        patch = patch * self.patch_mask
        pose = tuple(int(v) for v in map_pose)
        if self.backend == 'integer':
            aggregate_integer(self._conf, patch, pose, LOCAL_ANCHOR)
        else:
            import torch

            self._conf = aggregate_stn(torch.from_numpy(self._conf), torch.from_numpy(patch)[None],
                                       [pose], LOCAL_ANCHOR).numpy()
        if self._sum is not None and self._count is not None:
            rows, cols = patch_to_map_cells(pose, LOCAL_DEPTH, LOCAL_WIDTH, LOCAL_ANCHOR)
            inside = (rows >= 0) & (rows < self.size) & (cols >= 0) & (cols < self.size)
            seen = inside & self.patch_mask
            r, c = rows[seen], cols[seen]
            self._sum[:, r, c] += patch[:, seen]
            self._count[r, c] += 1.0
        self._combined = None
        self.n_updates += 1

    def _agreed(self) -> np.ndarray:
        """The confidences under the agreement rule (cached until the next update)."""
        if self._sum is None or self._count is None:
            return self._conf
        if self._combined is None:
            mean = self._sum / np.maximum(self._count, 1.0)
            out = self._conf.copy()
            for channels, threshold in ((slice(NAVIGABLE_CHANNEL, NAVIGABLE_CHANNEL + 1),
                                         self.agreement.navigable),
                                        (_OBJECT_CHANNELS, self.agreement.objects)):
                if threshold > 0.0:
                    block = mean[channels]
                    out[channels] = np.where(block >= threshold, self._conf[channels], block)
            self._combined = out
        return self._combined

    @classmethod
    def from_confidences(cls, conf: np.ndarray, backend: str = 'integer') -> SemanticMap:
        """A map holding ``conf`` ``[21, G, G]`` (e.g. a saved map, or a hand-made test map)."""
        conf = np.asarray(conf, dtype=np.float32)
        if conf.ndim != 3 or conf.shape[0] != N_MAP_CHANNELS or conf.shape[1] != conf.shape[2]:
            raise ValueError(f'confidences must be [21, G, G], got {conf.shape}')
        m = cls(size=conf.shape[1], backend=backend)
        m._conf[:] = conf
        return m

    def copy(self) -> SemanticMap:
        """An independent map with the same settings and confidences."""
        m = SemanticMap(size=self.size, backend=self.backend, patch_mask=self.patch_mask,
                        agreement=self.agreement)
        m._conf[:] = self._conf
        if m._sum is not None and m._count is not None and self._sum is not None \
                and self._count is not None:
            m._sum[:] = self._sum
            m._count[:] = self._count
        m.n_updates = self.n_updates
        return m

    @property
    def confidences(self) -> np.ndarray:
        """The aggregated map, ``float32 [21, G, G]`` (a read-only view; under the agreement
        rule when it is on)."""
        view = self._agreed().view()
        view.flags.writeable = False
        return view

    def navigable_confidence(self) -> np.ndarray:
        """Raw navigable channel ``float32 [G, G]``."""
        return self.confidences[NAVIGABLE_CHANNEL]

    def navigable(self) -> np.ndarray:
        """Post-processed navigable area ``bool [G, G]`` (:func:`postprocess_navigable`)."""
        return postprocess_navigable(self._agreed()[NAVIGABLE_CHANNEL])

    def channel(self, object_type: str) -> np.ndarray:
        """Confidence map ``[G, G]`` of a large type (aliases such as SinkBasin accepted)."""
        return self.confidences[self.channel_index(object_type)]

    @staticmethod
    def channel_index(object_type: str) -> int:
        """Channel of a large type; :class:`UnknownClassError` for small types or unknown names."""
        if not is_large(object_type):
            raise UnknownClassError(
                f'{object_type!r} is not a large object type; the map has {", ".join(LARGE_TYPES)}')
        index = map_channel(object_type)
        assert index is not None
        return index

    def max_cells(self, object_type: str, min_confidence: float = 0.5,
                  tol: float = 1e-6) -> np.ndarray:
        """All cells ``int [K, 2]`` (row, col; row-major) within ``tol`` of the class maximum.

        Raises :class:`NotObservedError` when the maximum is below ``min_confidence``.
        """
        conf = self.channel(object_type)
        best = float(conf.max())
        if best < min_confidence:
            raise NotObservedError(
                f'{object_type} is not on the semantic map (max confidence {best:.2f} < '
                f'{min_confidence})')
        return np.argwhere(conf >= best - tol)

    def best_cell(self, object_type: str, near: tuple[int, int] | None = None,
                  min_confidence: float = 0.5) -> tuple[int, int]:
        """Most confident cell ``(row, col)`` of a large type.

        Ties (cells within 1e-6 of the maximum; common with oracle 0/1 maps) go to the cell
        nearest to ``near`` (Euclidean; e.g. the agent's cell), then to the first in row-major
        order. Raises :class:`NotObservedError` when the maximum is below ``min_confidence``.
        """
        cells = self.max_cells(object_type, min_confidence)
        rows, cols = cells[:, 0], cells[:, 1]
        if near is None or len(rows) == 1:
            return int(rows[0]), int(cols[0])
        d2 = (rows - near[0]) ** 2 + (cols - near[1]) ** 2
        k = int(np.argmin(d2))  # first minimum = row-major order among equals
        return int(rows[k]), int(cols[k])
