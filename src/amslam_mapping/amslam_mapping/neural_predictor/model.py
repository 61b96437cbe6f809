"""The Neural SLAM local-map CNN (paper, appendix), scaled to a CPU.

The paper: a frozen ResNet-50 (Faster R-CNN) feature map per image -> the same 4-layer CNN
(3 x 3, stride 2, 256 features) per image -> a 4-layer FC network over the 3 concatenated
encodings (512, 512, 512, 128 * 7 * 10) -> reshaped ``[128, 10, 7]`` -> a 3-layer CNN (3 x 3,
stride 1; 256, 256, N_large + 1). Here no pretrained backbone exists, so the shared per-frame
encoder starts from the pixels (4 stride-2 conv layers, trained from scratch) and every width
is smaller; the shape of the design is kept: shared encoder, FC layers over the 3 encodings, a
conv head on the egocentric ``[C, 10, 7]`` grid.

One addition (``ipm_levels``, off with ``()``): a *geometric skip*. The camera is fixed (60 deg,
1.5 m, the slot's horizon), so every patch cell has a known pixel where its floor centre (and a
point ``sample_heights_m`` above it) appears in each frame. The encoder's intermediate feature
maps are sampled there (bilinear, a fixed grid computed from the camera model, zero outside the
image, with a flag per cell saying it is in view), reduced by a 1 x 1 conv and concatenated with
the FC layers' grid before the head. The FC path must learn the image -> grid correspondence
from data; with a frozen ResNet and 10 epochs the paper could afford that, a from-scratch
encoder on a CPU budget of a few epochs cannot (docs/neural_slam.md gives both figures).

Input: ``images float32 [B, K, 3, S, S]`` in [0, 1] (K = 3 horizon slots, 15 / 30 / 45 deg in
that order) and ``present float32 [B, K]`` (1 where the slot holds a frame; an absent slot's
encoding is zeroed). Output: ``logits float32 [B, 21, 10, 7]``, one independent binary logit
per channel and cell, in the layout of :mod:`amslam_mapping.local_predictor` (far row first, row
9 the agent's row, column 3 its column; channels 0-19 the large types, 20 navigable).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ..camera import CameraModel
from ..local_predictor import LOCAL_DEPTH, LOCAL_WIDTH, N_MAP_CHANNELS

PIXEL_MEAN = 0.5
PIXEL_STD = 0.25


@dataclass(frozen=True)
class ModelConfig:
    """Sizes of :class:`LocalMapNet` (saved in each checkpoint).

    Attributes:
        image_size: S, the side of the square input frames (the camera's frames are resized).
        horizons: the horizon (deg) of each input slot, in slot order.
        encoder_channels: widths of the per-frame conv layers (the first ``stem_kernel``
            square, then 3 x 3; all stride 2, so the encoding is ``[encoder_channels[-1],
            S / 16, S / 16]``).
        stem_kernel: the first conv layer's kernel size.
        fc_features: widths of the hidden FC layers; a last FC layer outputs
            ``grid_channels * 10 * 7``.
        grid_channels: features per cell of the grid the FC output is reshaped to.
        head_channels: widths of the hidden 3 x 3 head layers (then a 3 x 3 layer to 21).
        ipm_levels: encoder layers (0-based) whose outputs are sampled at the cells' pixels
            (the geometric skip; ``()``: the paper's design alone).
        sample_heights_m: heights above each cell's floor centre that are sampled.
        ipm_channels: the 1 x 1 reduction of the sampled features.
        fov_deg, eye_height_m, cell_m: the camera and the grid (docs/conventions.md).
    """

    image_size: int = 64
    horizons: tuple[int, ...] = (15, 30, 45)
    encoder_channels: tuple[int, ...] = (16, 24, 48, 64)
    stem_kernel: int = 3
    fc_features: tuple[int, ...] = (512, 256, 256)
    grid_channels: int = 32
    head_channels: tuple[int, ...] = (48, 48)
    ipm_levels: tuple[int, ...] = (1, 2)
    sample_heights_m: tuple[float, ...] = (0.0, 0.6)
    ipm_channels: int = 48
    fov_deg: float = 60.0
    eye_height_m: float = 1.5
    cell_m: float = 0.25
    depth: int = LOCAL_DEPTH
    width: int = LOCAL_WIDTH
    n_channels: int = N_MAP_CHANNELS

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> ModelConfig:
        """The config saved by :meth:`to_dict` (lists back to tuples)."""
        known: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v
                                 for k, v in values.items() if k in cls.__dataclass_fields__}
        return cls(**known)

    @property
    def encoding_side(self) -> int:
        side = self.image_size
        for _ in self.encoder_channels:
            side = (side + 1) // 2
        return side


def cell_pixels(config: ModelConfig) -> tuple[np.ndarray, np.ndarray]:
    """Where each patch cell appears: ``grid float32 [K, Z * D, W, 2]`` (x, y) in grid_sample's
    normalised coordinates (``align_corners=False``) and ``visible float32 [K, Z * D, W]``, for
    the K horizon slots and the Z sample heights (height-major rows)."""
    camera = CameraModel(config.image_size, config.image_size, config.fov_deg,
                         config.eye_height_m)
    rows, cols = np.mgrid[0:config.depth, 0:config.width]
    forward = (config.depth - 1 - rows) * config.cell_m
    right = (cols - config.width // 2) * config.cell_m
    grids, visible = [], []
    for horizon in config.horizons:
        xy, ok = [], []
        for height in config.sample_heights_m:
            points = np.stack([forward, right, np.full_like(forward, height)], axis=-1)
            u, v, z = camera.project(points.astype(np.float64), horizon)
            x = (u + 0.5) / config.image_size * 2 - 1
            y = (v + 0.5) / config.image_size * 2 - 1
            inside = (z > 0) & (np.abs(x) <= 1) & (np.abs(y) <= 1)
            xy.append(np.where(inside[..., None], np.stack([x, y], -1), 2.0))
            ok.append(inside)
        grids.append(np.concatenate(xy, axis=0))
        visible.append(np.concatenate(ok, axis=0))
    return np.stack(grids).astype(np.float32), np.stack(visible).astype(np.float32)


def _conv(c_in: int, c_out: int, kernel: int, stride: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, kernel, stride, kernel // 2, bias=False),
                         nn.BatchNorm2d(c_out), nn.ReLU(inplace=True))


class LocalMapNet(nn.Module):
    """Frames at 3 horizons of one (x, y, r) -> logits of the egocentric patch (module doc)."""

    grid: torch.Tensor
    visible: torch.Tensor

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.config = config
        blocks: list[nn.Module] = []
        c_in = 3
        for k, c_out in enumerate(config.encoder_channels):
            blocks.append(_conv(c_in, c_out, config.stem_kernel if k == 0 else 3, 2))
            c_in = c_out
        self.encoder = nn.ModuleList(blocks)
        n_in = len(config.horizons) * c_in * config.encoding_side ** 2
        fc: list[nn.Module] = []
        for n_out in config.fc_features:
            fc += [nn.Linear(n_in, n_out), nn.ReLU(inplace=True)]
            n_in = n_out
        cells = config.depth * config.width
        fc += [nn.Linear(n_in, config.grid_channels * cells), nn.ReLU(inplace=True)]
        self.fc = nn.Sequential(*fc)
        head_in = config.grid_channels
        if config.ipm_levels:
            grid, visible = cell_pixels(config)
            self.register_buffer('grid', torch.from_numpy(grid), persistent=False)
            self.register_buffer('visible', torch.from_numpy(visible), persistent=False)
            sampled = sum(config.encoder_channels[i] for i in config.ipm_levels)
            n_heights = len(config.sample_heights_m)
            k = len(config.horizons)
            self.ipm = _conv(k * n_heights * (sampled + 1), config.ipm_channels, 1, 1)
            head_in += config.ipm_channels
        head: list[nn.Module] = []
        for c_out in config.head_channels:
            head.append(_conv(head_in, c_out, 3, 1))
            head_in = c_out
        head.append(nn.Conv2d(head_in, config.n_channels, 3, 1, 1))
        self.head = nn.Sequential(*head)

    def _sample(self, levels: list[torch.Tensor], present: torch.Tensor) -> torch.Tensor:
        """Features at the cells' pixels: ``[B, K * Z * (C + 1), 10, 7]``."""
        cfg = self.config
        b, k = present.shape
        z, d, w = len(cfg.sample_heights_m), cfg.depth, cfg.width
        grid = self.grid.repeat(b, 1, 1, 1)                          # [B*K, Z*D, W, 2]
        parts = [F.grid_sample(f, grid, mode='bilinear', padding_mode='zeros',
                               align_corners=False) for f in levels]  # [B*K, C_l, Z*D, W]
        flag = self.visible.repeat(b, 1, 1)[:, None]
        x = torch.cat([*parts, flag], dim=1) * present.reshape(b * k, 1, 1, 1)  # absent: 0
        c = x.shape[1]
        x = x.reshape(b, k, c, z, d, w).permute(0, 1, 3, 2, 4, 5)
        return x.reshape(b, k * z * c, d, w)

    def forward(self, images: torch.Tensor, present: torch.Tensor) -> torch.Tensor:
        """``images [B, K, 3, S, S]`` in [0, 1], ``present [B, K]`` -> ``logits [B, 21, 10, 7]``."""
        b, k, c, h, w = images.shape
        x = (images.reshape(b * k, c, h, w) - PIXEL_MEAN) / PIXEL_STD
        levels = []
        for block in self.encoder:
            x = block(x)
            levels.append(x)
        codes = x.reshape(b, k, -1) * present.reshape(b, k, 1)
        cfg = self.config
        grid = self.fc(codes.reshape(b, -1)).reshape(b, cfg.grid_channels, cfg.depth, cfg.width)
        if cfg.ipm_levels:
            sampled = self._sample([levels[i] for i in cfg.ipm_levels], present)
            grid = torch.cat([grid, self.ipm(sampled)], dim=1)
        logits: torch.Tensor = self.head(grid)
        return logits


def count_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
