"""The agent's pinhole camera (docs/conventions.md) and back-projection to egocentric 3D points.

Egocentric metric frame used here: ``forward`` (m, ahead of the agent along its heading),
``right`` (m, to its right), ``height`` (m, above the floor). The camera sits at the centre of the
agent's cell, ``eye_height_m`` above the floor, tilted down by the horizon (degrees, positive
down). Depth is planar (metres along the optical axis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraModel:
    """Square-pixel pinhole camera.

    Attributes:
        width, height: image size in pixels.
        fov_deg: field of view (horizontal = vertical for square images), degrees.
        eye_height_m: camera height above the floor, metres.
    """

    width: int = 300
    height: int = 300
    fov_deg: float = 60.0
    eye_height_m: float = 1.5

    @property
    def focal_px(self) -> float:
        """Focal length ``(W / 2) / tan(fov / 2)`` in pixels."""
        return (self.width / 2.0) / math.tan(math.radians(self.fov_deg) / 2.0)

    @property
    def principal_point(self) -> tuple[float, float]:
        """``(cx, cy)`` = image centre ``((W - 1) / 2, (H - 1) / 2)`` in pixels."""
        return (self.width - 1) / 2.0, (self.height - 1) / 2.0

    def ray_directions(self, horizon_deg: float) -> np.ndarray:
        """Unnormalized ray of every pixel, ``[H, W, 3]`` (forward, right, height) per metre depth.

        Scaling a ray by the pixel's planar depth gives the point relative to the camera centre.
        """
        cx, cy = self.principal_point
        f = self.focal_px
        u = (np.arange(self.width, dtype=np.float64) - cx) / f  # right, per unit depth
        v = (np.arange(self.height, dtype=np.float64) - cy) / f  # down, per unit depth
        vv, uu = np.meshgrid(v, u, indexing='ij')
        h = math.radians(horizon_deg)
        ch, sh = math.cos(h), math.sin(h)
        # Optical axis o = (cos h, 0, -sin h); image-down axis d = (-sin h, 0, -cos h);
        # image-right axis = (0, 1, 0).
        fwd = ch - vv * sh
        right = uu
        up = -sh - vv * ch
        return np.stack([fwd, right, up], axis=-1)

    def backproject(self, depth_m: np.ndarray, horizon_deg: float) -> np.ndarray:
        """Egocentric 3D points ``[H, W, 3]`` (forward m, right m, height m above the floor)."""
        if depth_m.shape != (self.height, self.width):
            raise ValueError(f'depth must be [{self.height}, {self.width}], got {depth_m.shape}')
        pts = self.ray_directions(horizon_deg) * depth_m[..., None].astype(np.float64)
        pts[..., 2] += self.eye_height_m
        return pts

    def project(self, points: np.ndarray, horizon_deg: float) -> tuple[np.ndarray, np.ndarray,
                                                                       np.ndarray]:
        """Pixel ``(u, v)`` and planar depth of egocentric points ``[..., 3]`` (inverse of above).

        Points behind the camera get depth <= 0; callers check the image bounds.
        """
        h = math.radians(horizon_deg)
        ch, sh = math.cos(h), math.sin(h)
        fwd, right, up = points[..., 0], points[..., 1], points[..., 2] - self.eye_height_m
        depth = fwd * ch - up * sh
        down = -fwd * sh - up * ch
        cx, cy = self.principal_point
        with np.errstate(divide='ignore', invalid='ignore'):
            u = cx + self.focal_px * right / depth
            v = cy + self.focal_px * down / depth
        return u, v, depth
