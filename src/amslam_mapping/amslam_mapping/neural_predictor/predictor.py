"""The learned local predictor: :class:`NeuralLocalPredictor` (``local_predictor: neural``).

It reads ``frame.rgb`` only (``needs_ground_truth = False``): the camera's frames (300 x 300
in the graph) are resized to the network's input inside :meth:`NeuralLocalPredictor.predict`.
Frames at horizons the network was not trained on (the execution phase's 0, 60, -15) leave their
slot out; a pose with no frame at a trained horizon gives an all-zero patch, which adds nothing
to the max-pooled map.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ..local_predictor import LocalPredictor
from ..observations import CameraFrame
from . import checkpoint
from .frames import resize_rgb, slot_of
from .model import LocalMapNet


class NeuralLocalPredictor(LocalPredictor):
    """The Neural SLAM CNN behind the :class:`LocalPredictor` interface.

    Args:
        model: a trained :class:`LocalMapNet` (``checkpoint.load``).
        threads: torch's intra-op threads (None leaves torch's setting alone); the graph runs
            many processes on few cores, so the node uses 1.
    """

    needs_ground_truth = False

    def __init__(self, model: LocalMapNet, threads: int | None = 1) -> None:
        if threads is not None:
            torch.set_num_threads(threads)
        self.model = model.eval()
        self.config = model.config
        self.device = next(model.parameters()).device

    @classmethod
    def from_checkpoint(cls, path: str | Path | None = None, threads: int | None = 1,
                        device: str = 'cpu') -> NeuralLocalPredictor:
        """The predictor of a checkpoint file ('' or None: the shipped one)."""
        return cls(checkpoint.load(path, device), threads)

    def inputs(self, frames_per_pose: Sequence[Sequence[CameraFrame]]
               ) -> tuple[torch.Tensor, torch.Tensor]:
        """``images float [P, K, 3, S, S]`` in [0, 1] and ``present [P, K]`` of P poses."""
        cfg = self.config
        k, s = len(cfg.horizons), cfg.image_size
        images = np.zeros((len(frames_per_pose), k, 3, s, s), dtype=np.uint8)
        present = np.zeros((len(frames_per_pose), k), dtype=np.float32)
        for p, frames in enumerate(frames_per_pose):
            self.check_frames(frames)
            for frame in frames:
                slot = slot_of(cfg.horizons, frame.horizon_deg)
                if slot is None:
                    continue
                if frame.rgb is None:
                    raise ValueError('NeuralLocalPredictor needs frame.rgb')
                images[p, slot] = resize_rgb(frame.rgb[None], s)[0]
                present[p, slot] = 1.0
        return (torch.from_numpy(images).to(self.device).float().div_(255.0),
                torch.from_numpy(present).to(self.device))

    @torch.no_grad()
    def predict_many(self, frames_per_pose: Sequence[Sequence[CameraFrame]]) -> np.ndarray:
        """Patches ``float32 [P, 21, 10, 7]`` of P poses in one batch."""
        images, present = self.inputs(frames_per_pose)
        out = torch.sigmoid(self.model(images, present)) * (present.amax(1) > 0)[:, None, None,
                                                                                 None]
        result: np.ndarray = out.cpu().numpy().astype(np.float32)
        return result

    def predict(self, frames: Sequence[CameraFrame]) -> np.ndarray:
        """Patch ``float32 [21, 10, 7]`` in [0, 1] from 1 to 3 frames of one (x, y, r)."""
        patch: np.ndarray = self.predict_many([frames])[0]
        return patch


def from_parameters(settings: Any) -> LocalPredictor:
    """The registered ``neural`` predictor: ``settings.local_predictor_checkpoint`` ('' = the
    shipped checkpoint), one torch thread."""
    return NeuralLocalPredictor.from_checkpoint(
        getattr(settings, 'local_predictor_checkpoint', '') or None)
