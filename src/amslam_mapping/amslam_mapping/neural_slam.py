"""The affordance-aware semantic map: max-pooled local patches and navigable post-processing.

The map is ``G x G x (N_large + 1)`` (stored channel-first, ``float32 [21, 37, 37]``) in the map
frame (start pose at ``(18, 18)`` facing up). Each :meth:`SemanticMap.update` places one
egocentric local patch ``[21, 10, 7]`` at the agent's map pose (rotation + translation, by the
spatial transformer or its exact integer equivalent) and max-pools it into the map.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from amslam_common.map_frame import GRID_SIZE, MapPose
from amslam_common.vocabulary import LARGE_TYPES, NAVIGABLE_CHANNEL, is_large, map_channel

from .errors import NotObservedError, UnknownClassError
from .local_predictor import LOCAL_ANCHOR, LOCAL_DEPTH, LOCAL_WIDTH, N_MAP_CHANNELS
from .spatial_transformer import aggregate_integer, aggregate_stn

NAV_STRICT_THRESHOLD = 0.95
"""Map A of the post-processing: a cell is navigable when its confidence exceeds this."""
NAV_NEIGHBOUR_THRESHOLD = 0.5
"""Map B: a neighbour counts as navigable when its confidence exceeds this."""
NAV_MIN_NEIGHBOURS = 3
"""Map B: at least this many of the 4 neighbours (L1 distance 1) must be navigable."""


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
    """

    def __init__(self, size: int = GRID_SIZE, backend: str = 'integer',
                 patch_mask: np.ndarray | None = None) -> None:
        if backend not in ('integer', 'stn'):
            raise ValueError(f"backend must be 'integer' or 'stn', got {backend!r}")
        self.size = size
        self.backend = backend
        self.patch_mask = (np.ones((LOCAL_DEPTH, LOCAL_WIDTH), dtype=bool) if patch_mask is None
                           else np.asarray(patch_mask, dtype=bool))
        self._conf = np.zeros((N_MAP_CHANNELS, size, size), dtype=np.float32)
        self.n_updates = 0

    def reset(self) -> None:
        """Clear the map (new episode)."""
        self._conf[:] = 0.0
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
        self.n_updates += 1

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
        m = SemanticMap(size=self.size, backend=self.backend, patch_mask=self.patch_mask)
        m._conf[:] = self._conf
        m.n_updates = self.n_updates
        return m

    @property
    def confidences(self) -> np.ndarray:
        """The aggregated map, ``float32 [21, G, G]`` (a read-only view)."""
        view = self._conf.view()
        view.flags.writeable = False
        return view

    def navigable_confidence(self) -> np.ndarray:
        """Raw navigable channel ``float32 [G, G]``."""
        return self.confidences[NAVIGABLE_CHANNEL]

    def navigable(self) -> np.ndarray:
        """Post-processed navigable area ``bool [G, G]`` (:func:`postprocess_navigable`)."""
        return postprocess_navigable(self._conf[NAVIGABLE_CHANNEL])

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
