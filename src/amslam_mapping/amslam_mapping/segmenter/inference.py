"""The trained segmenter as the mapping and the interaction use it: RGB in, instances out.

    seg = Segmenter.load()                      # the shipped checkpoint ('' or None)
    for det in seg.detect(rgb):                 # rgb uint8 [H, W, 3], any size
        det.object_type, det.mask, det.confidence   # bool [H, W] mask, confidence in [0, 1]

The frame is resized to the model's input (area interpolation), the network runs once, the
instances are found at the model's resolution (:mod:`.postprocess`) and their masks returned at
the frame's size (nearest neighbour). Nothing but the RGB image is read.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch

from ..observations import Detection
from .classes import CLASS_NAMES, INSTANCE_CLASSES, N_CLASSES, SMALL_CLASSES
from .model import SegmenterConfig, SegmenterNet
from .postprocess import (
    FEATURES,
    PRIOR_CALIBRATION,
    InstanceMaps,
    confidences,
    instances_from_maps,
    resize_labels,
)

SHIPPED_CHECKPOINT = Path(__file__).resolve().parent / 'checkpoints' / 'segmenter.pt'


def checkpoint_path(path: str | Path | None) -> Path:
    """``path``, or the shipped checkpoint for ``None`` / ``''``."""
    return SHIPPED_CHECKPOINT if path in (None, '') else Path(str(path))


def save_checkpoint(path: Path, net: SegmenterNet, calibration: np.ndarray,
                    extra: dict[str, Any] | None = None) -> None:
    """Weights, network config, class names, calibration weights and ``extra`` in one file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().to('cpu').clone() for k, v in net.state_dict().items()}
    torch.save({'format': 1, 'config': net.config.to_dict(), 'classes': list(CLASS_NAMES),
                'state_dict': state, 'calibration': np.asarray(calibration, float).tolist(),
                'extra': extra or {}}, path)


def load_network(path: Path) -> tuple[SegmenterNet, dict[str, Any]]:
    """The network of a checkpoint written by :func:`save_checkpoint`, and the whole payload
    (its calibration is not checked here: :meth:`Segmenter.load` does)."""
    if not path.is_file():
        raise FileNotFoundError(f'segmenter checkpoint {path} not found (train one: '
                                'python -m amslam_mapping.segmenter train)')
    payload = torch.load(path, map_location='cpu', weights_only=True)
    if list(payload['classes']) != list(CLASS_NAMES):
        raise ValueError(f'{path}: trained on other classes than amslam_common.objects')
    net = SegmenterNet(SegmenterConfig.from_dict(payload['config']))
    net.load_state_dict(payload['state_dict'])
    return net, payload


_INSTANCE_CLASS = np.zeros(N_CLASSES, dtype=bool)
_INSTANCE_CLASS[list(INSTANCE_CLASSES)] = True


@dataclass
class FrameMaps:
    """The network's output for a batch, at the model's resolution ``S``.

    Attributes:
        classes: ``int64 [B, S, S]`` arg-max class.
        top_prob: ``float32 [B, S, S]`` its softmax probability (1 on structure pixels, which
            are never instances).
        boundary: ``float32 [B, S, S]`` boundary probability.
    """

    classes: np.ndarray
    top_prob: np.ndarray
    boundary: np.ndarray
    type_logits: Any = None
    """``torch.Tensor [B, S, S, C]`` the type logits, when asked for (their softmax is taken
    only if a query needs it)."""


@dataclass
class FrameAnalysis:
    """One frame's instances (:meth:`Segmenter.detect`) and the softmax they came from.

    :meth:`query` asks the softmax for one type directly: the arg-max instances lose an object
    whose pixels split their votes between look-alike types (a mug read as part cup, part
    bowl), while the probability of the asked type, summed over its classes, still stands out
    where the object is.
    """

    detections: list[Detection]
    probabilities: np.ndarray | None
    """``float32 [S, S, C]`` the softmax over the types (from ``logits`` at the first query)."""
    frame_shape: tuple[int, int]
    min_area: int = 2
    logits: Any = None
    """``torch.Tensor [S, S, C]`` the type logits the softmax is taken from when needed."""
    classes: np.ndarray | None = None
    """``int [S, S]`` the arg-max class of each pixel (for :meth:`sightings`)."""

    def _probabilities(self) -> np.ndarray | None:
        if self.probabilities is None and self.logits is not None:
            with torch.inference_mode():
                self.probabilities = torch.softmax(self.logits.float(), dim=-1).cpu().numpy()
            self.logits = None
        return self.probabilities

    def query(self, class_indices: list[int], threshold: float) -> list[Detection]:
        """The 4-connected components where the summed probability of ``class_indices``
        reaches ``threshold``, as detections of the first class's type, masks at the frame's
        size. Their confidence is the component's mean probability of the type: a score, NOT
        calibrated like the instances' (the calibration is fitted to arg-max instances)."""
        probabilities = self._probabilities()
        if probabilities is None:
            raise ValueError('this analysis kept no probabilities (analyse(rgb, True))')
        if not class_indices:
            return []
        prob = probabilities[..., class_indices].sum(axis=-1)
        region = prob >= threshold
        if not region.any():
            return []
        n, lab = cv2.connectedComponents(region.view(np.uint8), connectivity=4,
                                         ltype=cv2.CV_32S)
        flat = lab.ravel()
        area = np.bincount(flat, minlength=n)
        mass = np.bincount(flat, weights=prob.ravel(), minlength=n)
        keep = [k for k in range(1, n) if area[k] >= self.min_area]
        if not keep:
            return []
        height, width = self.frame_shape
        big = resize_labels(lab.astype(np.int32), height, width)
        name = CLASS_NAMES[class_indices[0]]
        out = []
        for k in keep:
            mask = big == k
            if mask.any():
                out.append(Detection(name, mask, float(mass[k] / area[k])))
        return out

    def sightings(self, class_indices: Sequence[int], threshold: float,
                  min_pixels: int) -> list[Detection]:
        """One type-query region per class of ``class_indices`` whose probability reaches
        ``threshold`` on at least ``min_pixels`` pixels (at the model's resolution), among the
        pixels whose arg-max is an object class (a small object hides among look-alike object
        types, not in the floor; and those pixels are a fifth of a frame, which keeps this
        cheap enough for every frame): a detection (``query=True``) with the region's mask at
        the frame's size and its mean probability as the score (uncalibrated). For the
        small-object store, which needs a sighting of each type the arg-max instances miss."""
        if self.probabilities is None and self.logits is None:
            raise ValueError('this analysis kept no probabilities (analyse(rgb, True))')
        if self.classes is None:
            raise ValueError('sightings need the arg-max class map of the analysis')
        indices = [int(k) for k in class_indices]
        where = _INSTANCE_CLASS[self.classes]
        if not indices or not where.any():
            return []
        if self.probabilities is not None:
            prob = self.probabilities[where]
        else:
            with torch.inference_mode():
                rows = self.logits[torch.from_numpy(where)].float()
                prob = torch.softmax(rows, dim=-1).cpu().numpy()
        passed = prob >= threshold
        counts = passed.sum(axis=0)
        height, width = self.frame_shape
        out = []
        for k in indices:
            if counts[k] < max(min_pixels, 1):
                continue
            region = np.zeros(where.shape, dtype=np.int32)
            region[where] = passed[:, k]
            mask = resize_labels(region, height, width) > 0
            if mask.any():
                out.append(Detection(CLASS_NAMES[k], mask, float(prob[passed[:, k], k].mean()),
                                     query=True))
        return out


class Segmenter:
    """A loaded segmenter (network + calibration); see the module docstring."""

    def __init__(self, net: SegmenterNet, calibration: np.ndarray, device: str = 'cpu',
                 min_area: int = 2, source: str = '') -> None:
        self.net = net.to(device).eval()
        self.device = torch.device(device)
        if self.device.type == 'cpu':
            self.net = self.net.memory_format(True)
        self.calibration = np.asarray(calibration, dtype=np.float64)
        self.size = net.config.size
        self.min_area = min_area
        self.source = source
        self.instance_classes = np.zeros(net.config.n_classes, dtype=bool)
        self.instance_classes[list(INSTANCE_CLASSES)] = True
        self.small_classes = np.zeros(net.config.n_classes, dtype=bool)
        self.small_classes[list(SMALL_CLASSES)] = True
        self._instance_mask = torch.from_numpy(self.instance_classes)

    @classmethod
    def load(cls, path: str | Path | None = None, device: str = 'cpu') -> Segmenter:
        """A checkpoint written by :func:`save_checkpoint` ('' or None: the shipped one)."""
        where = checkpoint_path(path)
        net, payload = load_network(where)
        calibration = np.asarray(payload['calibration'], dtype=np.float64)
        if calibration.shape != PRIOR_CALIBRATION.shape:
            raise ValueError(
                f'{where}: a calibration of shape {calibration.shape}, this version expects '
                f'{PRIOR_CALIBRATION.shape} ({len(FEATURES)} features per group); fit it again: '
                f'python -m amslam_mapping.segmenter calibrate --checkpoint {where} --out NEW.pt')
        return cls(net, calibration, device, source=str(where))

    # -- the network ------------------------------------------------------------------------
    def prepare(self, rgb: np.ndarray) -> np.ndarray:
        """``uint8 [H, W, 3] -> uint8 [S, S, 3]`` (area interpolation when shrinking)."""
        if rgb.shape[:2] == (self.size, self.size):
            return rgb
        shrink = rgb.shape[0] > self.size
        return np.asarray(cv2.resize(rgb, (self.size, self.size),
                                     interpolation=cv2.INTER_AREA if shrink
                                     else cv2.INTER_LINEAR))

    @torch.inference_mode()
    def maps(self, batch: np.ndarray, keep_probabilities: bool = False) -> FrameMaps:
        """``uint8 [B, S, S, 3]`` frames at the model's size -> :class:`FrameMaps` (with the
        type logits when ``keep_probabilities``, for a softmax taken later if needed)."""
        x = torch.from_numpy(np.ascontiguousarray(batch)).to(self.device)
        x = x.permute(0, 3, 1, 2).float().div_(255.0)
        if self.device.type == 'cpu':
            x = x.contiguous(memory_format=torch.channels_last)
        logits = self.net(x)
        n = self.net.config.n_classes
        # [B, S, S, C]: contiguous for channels-last output, so the reductions run along memory
        types = logits[:, :n].permute(0, 2, 3, 1)
        best, classes = types.max(dim=-1)
        # the softmax's top probability, where it is used: pixels of instance classes
        top = torch.ones_like(best)
        where = self._instance_mask.to(classes.device)[classes]
        rows = types[where]
        top[where] = (rows - best[where].unsqueeze(-1)).exp_().sum(dim=-1).reciprocal_()
        boundary = torch.sigmoid(logits[:, n])
        return FrameMaps(classes.cpu().numpy(), top.float().cpu().numpy(),
                         boundary.float().cpu().numpy(), types if keep_probabilities else None)

    # -- instances --------------------------------------------------------------------------
    def instances(self, maps: FrameMaps, k: int = 0) -> tuple[InstanceMaps, np.ndarray]:
        """The instances of frame ``k`` of ``maps`` at the model's resolution and their
        confidences ``float [N]``."""
        found = instances_from_maps(maps.classes[k], maps.top_prob[k], maps.boundary[k],
                                    self.instance_classes, self.small_classes, self.min_area)
        feats = np.array([inst.features for inst in found.instances],
                         dtype=np.float32).reshape(len(found.instances), len(FEATURES))
        conf = confidences(feats, self.calibration) if len(feats) else np.zeros(0)
        return found, conf

    def detect(self, rgb: np.ndarray) -> list[Detection]:
        """``uint8 [H, W, 3]`` -> one :class:`Detection` per instance, masks ``bool [H, W]``."""
        return self.analyse(rgb, keep_probabilities=False).detections

    def analyse(self, rgb: np.ndarray, keep_probabilities: bool = True) -> FrameAnalysis:
        """:meth:`detect`'s instances and (``keep_probabilities``) the per-pixel type
        probabilities of the same network pass, for :meth:`FrameAnalysis.query`."""
        height, width = rgb.shape[:2]
        maps = self.maps(self.prepare(rgb)[None], keep_probabilities)
        found, conf = self.instances(maps)
        out = []
        if found.instances:
            labels = resize_labels(found.labels, height, width)
            for inst, c in zip(found.instances, conf, strict=True):
                mask = labels == inst.label
                if mask.any():
                    out.append(Detection(CLASS_NAMES[inst.class_index], mask, float(c)))
        logits = None if maps.type_logits is None else maps.type_logits[0]
        return FrameAnalysis(out, None, (height, width), self.min_area, logits, maps.classes[0])
