"""Rigid placement of egocentric patches into the allocentric map, and the reverse view.

Two implementations of the same transform, proven equal by tests/mapping:

- a *spatial transformer* (``torch.nn.functional.affine_grid`` + ``grid_sample``), as in the
  paper and Neural Active SLAM: the affine parameters are computed exactly from the known pose,
  so nearest sampling reproduces integer cell placement;
- an *integer* version (numpy fancy indexing) that maps every patch cell to its map cell.

Egocentric frames (docs/conventions.md): an array ``[C, D, W]`` oriented as if the agent faced up,
with the agent's own cell at the *anchor* ``(ai, aj)``. Patch cell ``(i, j)`` lies
``ahead = ai - i`` cells in front of the agent and ``lateral = j - aj`` cells to its right, i.e. at
map cell ``(row, col) + ahead * forward(rot) + lateral * right(rot)``. For the paper's local patch
(D = 10, W = 7) the anchor is ``(9, 3)``; for the explored-area patch (5 x 3) it is ``(4, 1)``; for
the egocentric explored map (37 x 37) it is the centre ``(18, 18)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from amslam_common.map_frame import forward_vector, right_vector

# torch is imported where a spatial transformer runs: the integer path, and the nodes that only
# use it, start without torch's ~2 s import.
if TYPE_CHECKING:
    import torch


def default_anchor(depth: int, width: int) -> tuple[int, int]:
    """Anchor of a patch that starts at the agent's row: last row, middle column."""
    return depth - 1, width // 2


def patch_to_map_cells(pose: Sequence[int], depth: int, width: int,
                       anchor: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Map ``(rows, cols)`` (int arrays ``[D, W]``) of every cell of an egocentric patch.

    ``pose`` is the agent's map pose ``(row, col, rot)``. Cells may fall outside the map.
    """
    row, col, rot = (int(v) for v in pose)
    ai, aj = default_anchor(depth, width) if anchor is None else anchor
    fr, fc = forward_vector(rot)
    rr, rc = right_vector(rot)
    i, j = np.meshgrid(np.arange(depth), np.arange(width), indexing='ij')
    ahead = ai - i
    lateral = j - aj
    return row + ahead * fr + lateral * rr, col + ahead * fc + lateral * rc


def aggregate_integer(grid: np.ndarray, patch: np.ndarray, pose: Sequence[int],
                      anchor: tuple[int, int] | None = None) -> np.ndarray:
    """Max-pool one egocentric patch into ``grid`` in place (integer placement) and return it.

    Args:
        grid: ``[C, H, W]`` map (any real dtype), modified in place.
        patch: ``[C, D, Wp]`` egocentric patch (far row first), same C.
        pose: agent map pose ``(row, col, rot)``.
        anchor: agent cell in the patch; default ``(D - 1, Wp // 2)``.
    """
    if patch.ndim != 3 or grid.ndim != 3 or patch.shape[0] != grid.shape[0]:
        raise ValueError(f'grid [C,H,W] and patch [C,D,W] needed, got {grid.shape}, {patch.shape}')
    _, depth, width = patch.shape
    rows, cols = patch_to_map_cells(pose, depth, width, anchor)
    ok = (rows >= 0) & (rows < grid.shape[1]) & (cols >= 0) & (cols < grid.shape[2])
    r, c = rows[ok], cols[ok]
    # A rigid placement maps distinct patch cells to distinct map cells, so plain assignment of
    # the element-wise maximum is exact (no duplicate indices).
    grid[:, r, c] = np.maximum(grid[:, r, c], patch[:, ok])
    return grid


def egocentric_integer(grid: np.ndarray, pose: Sequence[int], depth: int, width: int,
                       anchor: tuple[int, int] | None = None, fill: float = 0.0) -> np.ndarray:
    """The ``[C, D, W]`` egocentric view of an allocentric ``[C, H, W]`` map (integer gather).

    Cell ``(i, j)`` of the result is the map cell that egocentric cell occupies at ``pose``;
    cells outside the map get ``fill``.
    """
    rows, cols = patch_to_map_cells(pose, depth, width, anchor)
    ok = (rows >= 0) & (rows < grid.shape[1]) & (cols >= 0) & (cols < grid.shape[2])
    out = np.full((grid.shape[0], depth, width), fill, dtype=grid.dtype)
    out[:, ok] = grid[:, rows[ok], cols[ok]]
    return out


# ------------------------------------------------------------------------ spatial transformer


def _axis_norm(size_x: int, size_y: int) -> tuple[np.ndarray, np.ndarray]:
    """(pixel -> normalized, normalized -> pixel) 3x3 matrices over homogeneous (x=col, y=row).

    With ``align_corners=False`` pixel ``p`` of an axis of length ``S`` has centre
    ``n = (2 p + 1) / S - 1``.
    """
    to_norm = np.array([[2.0 / size_x, 0.0, 1.0 / size_x - 1.0],
                        [0.0, 2.0 / size_y, 1.0 / size_y - 1.0],
                        [0.0, 0.0, 1.0]])
    to_pix = np.array([[size_x / 2.0, 0.0, (size_x - 1) / 2.0],
                       [0.0, size_y / 2.0, (size_y - 1) / 2.0],
                       [0.0, 0.0, 1.0]])
    return to_norm, to_pix


def _map_to_patch_pix(pose: Sequence[int], anchor: tuple[int, int]) -> np.ndarray:
    """3x3 affine on homogeneous (col, row): map cell -> egocentric patch cell ``(j, i)``.

    Inverse of the placement: with ``d = (R - row, C - col)``, ``ahead = d . forward``,
    ``lateral = d . right``, the patch cell is ``i = ai - ahead``, ``j = aj + lateral``.
    """
    row, col, rot = (int(v) for v in pose)
    ai, aj = anchor
    fr, fc = forward_vector(rot)
    rr, rc = right_vector(rot)
    # j = aj + rr (R - row) + rc (C - col);  i = ai - fr (R - row) - fc (C - col)
    return np.array([
        [rc, rr, aj - rr * row - rc * col],
        [-fc, -fr, ai + fr * row + fc * col],
        [0.0, 0.0, 1.0],
    ], dtype=np.float64)


def _patch_to_map_pix(pose: Sequence[int], anchor: tuple[int, int]) -> np.ndarray:
    """3x3 affine on homogeneous (j, i) -> (col, row): egocentric cell -> map cell."""
    return np.linalg.inv(_map_to_patch_pix(pose, anchor))


def stn_theta_place(pose: Sequence[int], patch_hw: tuple[int, int], map_hw: tuple[int, int],
                    anchor: tuple[int, int] | None = None) -> np.ndarray:
    """Spatial-transformer parameters ``[2, 3]`` that place a patch into the map.

    ``affine_grid(theta, (N, C, H, W))`` over the *map* then samples the *patch*
    (``align_corners=False``): each output map cell reads the patch cell that lands on it.
    """
    depth, width = patch_hw
    anchor = default_anchor(depth, width) if anchor is None else anchor
    out_norm_to_pix = _axis_norm(map_hw[1], map_hw[0])[1]
    in_pix_to_norm = _axis_norm(width, depth)[0]
    return (in_pix_to_norm @ _map_to_patch_pix(pose, anchor) @ out_norm_to_pix)[:2]


def stn_theta_view(pose: Sequence[int], view_hw: tuple[int, int], map_hw: tuple[int, int],
                   anchor: tuple[int, int] | None = None) -> np.ndarray:
    """Spatial-transformer parameters ``[2, 3]`` for the egocentric view of the map at ``pose``.

    ``affine_grid(theta, (N, C, D, W))`` over the *view* then samples the *map*.
    """
    depth, width = view_hw
    anchor = default_anchor(depth, width) if anchor is None else anchor
    out_norm_to_pix = _axis_norm(width, depth)[1]
    in_pix_to_norm = _axis_norm(map_hw[1], map_hw[0])[0]
    return (in_pix_to_norm @ _patch_to_map_pix(pose, anchor) @ out_norm_to_pix)[:2]


def stn_warp(source: torch.Tensor, theta: torch.Tensor, out_hw: tuple[int, int],
             mode: str = 'nearest') -> torch.Tensor:
    """``grid_sample`` of ``source`` ``[N, C, h, w]`` by ``theta`` ``[N, 2, 3]`` to ``out_hw``.

    Zero padding outside the source; ``align_corners=False``. ``mode='nearest'`` is exact for the
    integer poses used here; ``'bilinear'`` agrees up to float rounding and is differentiable in
    theta as well.
    """
    import torch.nn.functional as F

    n, c = source.shape[:2]
    grid = F.affine_grid(theta.to(source.dtype), [n, c, out_hw[0], out_hw[1]],
                         align_corners=False)
    return F.grid_sample(source, grid, mode=mode, padding_mode='zeros', align_corners=False)


def place_patches_stn(patches: torch.Tensor, poses: Sequence[Sequence[int]],
                      map_hw: tuple[int, int], anchor: tuple[int, int] | None = None,
                      mode: str = 'nearest') -> torch.Tensor:
    """Warp a batch of egocentric patches ``[N, C, D, W]`` into map frame ``[N, C, H, W]``.

    Cells the patch does not cover are 0 (the identity of max-pooling for values >= 0).
    """
    if patches.ndim != 4 or patches.shape[0] != len(poses):
        raise ValueError(f'patches [N,C,D,W] with N poses needed, got {tuple(patches.shape)}')
    import torch

    hw = (patches.shape[2], patches.shape[3])
    theta = torch.from_numpy(np.stack([stn_theta_place(p, hw, map_hw, anchor) for p in poses]))
    return stn_warp(patches, theta, map_hw, mode)


def aggregate_stn(grid: torch.Tensor, patches: torch.Tensor, poses: Sequence[Sequence[int]],
                  anchor: tuple[int, int] | None = None, mode: str = 'nearest') -> torch.Tensor:
    """Max-pool a batch of patches ``[N, C, D, W]`` into ``grid`` ``[C, H, W]``; returns new grid.

    Patch values must be >= 0 (confidences), since uncovered cells warp to 0.
    """
    import torch

    warped = place_patches_stn(patches, poses, (grid.shape[1], grid.shape[2]), anchor, mode)
    return torch.maximum(grid, warped.amax(dim=0))


def egocentric_stn(grid: torch.Tensor, pose: Sequence[int], view_hw: tuple[int, int],
                   anchor: tuple[int, int] | None = None, mode: str = 'nearest') -> torch.Tensor:
    """Spatial-transformer egocentric view ``[C, D, W]`` of a map ``[C, H, W]`` (0 outside)."""
    import torch

    theta = torch.from_numpy(stn_theta_view(pose, view_hw, (grid.shape[1], grid.shape[2]),
                                            anchor))[None]
    return stn_warp(grid[None], theta, view_hw, mode)[0]
