"""Frames -> the network's input: area resizing and horizon slots (no simulator, no ROS).

The same function prepares the training frames (the dataset's 128 px) and the camera's 300 px
frames at inference, so that both reach the network resized the same way (area averaging,
rounded back to uint8).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
import torch.nn.functional as F


def resize_rgb(rgb: np.ndarray, size: int) -> np.ndarray:
    """``uint8 [N, H, W, 3]`` -> ``uint8 [N, 3, size, size]`` by area averaging."""
    if rgb.ndim != 4 or rgb.shape[-1] != 3:
        raise ValueError(f'rgb must be [N, H, W, 3], got {rgb.shape}')
    x = torch.from_numpy(np.ascontiguousarray(rgb)).permute(0, 3, 1, 2).float()
    if x.shape[-2:] != (size, size):
        x = F.adaptive_avg_pool2d(x, (size, size))
    return x.round_().clamp_(0, 255).to(torch.uint8).numpy()


def slot_of(horizons: Sequence[int], horizon_deg: int) -> int | None:
    """The input slot of a frame's horizon, or None for a horizon the model was not trained on."""
    try:
        return list(horizons).index(int(horizon_deg))
    except ValueError:
        return None
