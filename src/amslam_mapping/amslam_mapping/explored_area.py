"""The explored-area modality of the multimodal exploration module.

At every exploration step the agent marks a ``5 x 3`` egocentric rectangle (its own row and the 4
rows ahead, its column and one each side; agent cell ``[4, 1]``). The rectangles are placed in
the map frame with the same rigid transform as the semantic map (spatial transformer or its
integer equivalent) and max-pooled. The exploration policy consumes the *egocentric* view: the
aggregated map re-sampled so that the agent is at the centre ``(18, 18)`` facing up, marked 2.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from amslam_common.map_frame import GRID_SIZE, MapPose

from .spatial_transformer import (
    aggregate_integer,
    aggregate_stn,
    egocentric_integer,
    egocentric_stn,
)

EXPLORED_DEPTH = 5
"""Rows of the single-step explored patch: the agent's row and 4 ahead."""
EXPLORED_WIDTH = 3
"""Columns of the single-step explored patch."""
EXPLORED_ANCHOR = (EXPLORED_DEPTH - 1, EXPLORED_WIDTH // 2)
"""The agent's cell in the single-step patch, ``(4, 1)``."""
AGENT_MARK = 2.0
"""Value of the agent's cell in the explored-area maps."""


class ExploredArea:
    """Accumulates single-step explored rectangles in the map frame (``float32 [G, G]``, 0/1).

    Args:
        size: G (37).
        backend: ``'integer'`` or ``'stn'`` (identical results).
        patch: the single-step egocentric mask ``[D, W]`` (default ones ``[5, 3]``, agent at the
            middle of the last row).
    """

    def __init__(self, size: int = GRID_SIZE, backend: str = 'integer',
                 patch: np.ndarray | None = None) -> None:
        if backend not in ('integer', 'stn'):
            raise ValueError(f"backend must be 'integer' or 'stn', got {backend!r}")
        self.size = size
        self.backend = backend
        self.patch = (np.ones((EXPLORED_DEPTH, EXPLORED_WIDTH), dtype=np.float32) if patch is None
                      else np.asarray(patch, dtype=np.float32))
        self._anchor = (self.patch.shape[0] - 1, self.patch.shape[1] // 2)
        self._grid = np.zeros((1, size, size), dtype=np.float32)
        self.pose: MapPose | None = None

    def reset(self) -> None:
        """Clear (new episode)."""
        self._grid[:] = 0.0
        self.pose = None

    def update(self, map_pose: MapPose | Sequence[int]) -> None:
        """Mark the single-step explored rectangle at ``map_pose``; it becomes the current pose."""
        pose = MapPose(*(int(v) for v in map_pose))
        if self.backend == 'integer':
            aggregate_integer(self._grid, self.patch[None], pose, self._anchor)
        else:
            import torch

            self._grid = aggregate_stn(torch.from_numpy(self._grid),
                                       torch.from_numpy(self.patch)[None, None], [pose],
                                       self._anchor).numpy()
        self.pose = pose

    def set_pose(self, map_pose: MapPose | Sequence[int]) -> None:
        """Move the agent marker without marking (e.g. for injected steps the policy masks)."""
        self.pose = MapPose(*(int(v) for v in map_pose))

    @classmethod
    def from_allocentric(cls, cells: np.ndarray, pose: MapPose | Sequence[int] | None = None,
                         backend: str = 'integer') -> ExploredArea:
        """Rebuild an area from an :meth:`allocentric` map ``[G, G]`` (e.g. a received message).

        Every cell > 0 counts as explored, the agent mark (2) included: the agent's cell is
        marked by every update at that pose.
        """
        cells = np.asarray(cells)
        if cells.ndim != 2 or cells.shape[0] != cells.shape[1]:
            raise ValueError(f'explored area must be a square [G, G] map, got {cells.shape}')
        area = cls(size=cells.shape[0], backend=backend)
        area._grid[0] = (cells > 0).astype(np.float32)
        if pose is not None:
            area.set_pose(pose)
        return area

    def allocentric(self, mark_agent: bool = True) -> np.ndarray:
        """The aggregated explored area in the map frame, ``float32 [G, G]``.

        Values: 1 explored, 0 not, and 2 at the current pose's cell when ``mark_agent``.
        """
        out = self._grid[0].copy()
        if mark_agent and self.pose is not None:
            r, c = self.pose.row, self.pose.col
            if 0 <= r < self.size and 0 <= c < self.size:
                out[r, c] = AGENT_MARK
        return out

    def egocentric(self, map_pose: MapPose | Sequence[int] | None = None) -> np.ndarray:
        """The policy's view ``float32 [G, G]``: agent at the centre ``(18, 18)`` facing up.

        Cell ``(i, j)`` shows the map cell ``18 - i`` ahead and ``j - 18`` right of the agent
        (0 beyond the map); the centre is 2. ``map_pose`` defaults to the last update's pose.
        """
        pose = self.pose if map_pose is None else MapPose(*(int(v) for v in map_pose))
        if pose is None:
            raise ValueError('no pose yet: call update() first or pass map_pose')
        anchor = (self.size // 2, self.size // 2)
        if self.backend == 'integer':
            view = egocentric_integer(self._grid, pose, self.size, self.size, anchor)[0]
        else:
            import torch

            view = egocentric_stn(torch.from_numpy(self._grid), pose, (self.size, self.size),
                                  anchor).numpy()[0]
        view = view.copy()
        view[anchor] = AGENT_MARK
        return view


def explored_from_poses(poses: Sequence[Sequence[int]], size: int = GRID_SIZE) -> ExploredArea:
    """An :class:`ExploredArea` after updating at every pose of a trajectory."""
    area = ExploredArea(size)
    for pose in poses:
        area.update(pose)
    return area

