"""Training: per-pixel weighted cross-entropy over the types plus a boundary loss, AdamW with a
warm-up and cosine decay over a budget of steps *or* minutes (whichever ends first), checkpoints
chosen on the held-out train floor plans, then the confidence calibration fitted there.

The schedule's progress is ``max(step / steps, elapsed / budget)``: the budget is
``max_minutes`` of this process's CPU time (``clock='cpu'``: what one idle core gives in as many
wall-clock minutes, so a shared machine's load does not shorten the training) or of wall-clock
time (``clock='wall'``), and a run never takes more than ``max_wall_minutes`` of wall-clock
time. It ends with a fully decayed learning rate either way. Training reads random ``crop`` x
``crop`` windows (the network is fully convolutional; inference sees whole frames).
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from amslam_common.progress import NullStream, Progress, TextSink

from .classes import BOUNDARY_BIT, N_CLASSES
from .data import Frames
from .evaluation import Accumulator, evaluate
from .inference import Segmenter
from .model import SegmenterConfig, SegmenterNet
from .postprocess import FEATURES, PRIOR_CALIBRATION, confidences, fit_calibration


@dataclass(frozen=True)
class TrainSettings:
    """What a training run does (the sidecar records all of it)."""

    steps: int = 6000
    max_minutes: float = 22.0
    clock: str = 'cpu'
    max_wall_minutes: float = 25.0
    batch: int = 16
    crop: int = 96
    lr: float = 3e-3
    weight_decay: float = 1e-4
    warmup: float = 0.03
    boundary_weight: float = 1.0
    boundary_pos_weight: float = 5.0
    class_weight_power: float = 0.5
    max_class_weight: float = 20.0
    loss_stride: int = 2
    checkpoints_at: tuple[float, ...] = (0.6, 0.8, 1.0)
    selection_frames: int = 600
    widths: tuple[int, ...] = (24, 32, 64, 96, 128)
    seed: int = 0

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out['checkpoints_at'] = list(self.checkpoints_at)
        out['widths'] = list(self.widths)
        return out


@dataclass
class TrainResult:
    """The chosen network, its calibration, and what happened."""

    net: SegmenterNet
    calibration: np.ndarray
    history: list[dict[str, Any]] = field(default_factory=list)
    validation: dict[str, Any] = field(default_factory=dict)
    steps: int = 0
    images: int = 0
    seconds: float = 0.0
    wall_seconds: float = 0.0


def class_weights(targets: np.ndarray, power: float, cap: float, sample: int = 2000,
                  seed: int = 0) -> np.ndarray:
    """``float32 [C]``: ``(median frequency / frequency) ** power`` clipped to ``[1/cap, cap]``
    (pixel frequencies of a sample of frames; absent classes get ``cap``)."""
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(targets), size=min(sample, len(targets)), replace=False)
    counts = np.bincount((targets[pick] & (BOUNDARY_BIT - 1)).ravel(), minlength=N_CLASSES)
    freq = counts / max(counts.sum(), 1)
    median = float(np.median(freq[freq > 0])) if (freq > 0).any() else 1.0
    with np.errstate(divide='ignore'):
        w = np.where(freq > 0, (median / np.maximum(freq, 1e-12)) ** power, cap)
    return np.clip(w, 1.0 / cap, cap).astype(np.float32)


def learning_rate(settings: TrainSettings, progress: float) -> float:
    """Linear warm-up over ``warmup`` of the run, then cosine decay to 0."""
    if progress < settings.warmup:
        return settings.lr * max(progress / settings.warmup, 0.01)
    rest = (progress - settings.warmup) / max(1.0 - settings.warmup, 1e-9)
    return settings.lr * 0.5 * (1.0 + math.cos(math.pi * min(rest, 1.0)))


def augment(rgb: torch.Tensor, targets: torch.Tensor, generator: torch.Generator,
            crop: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """Random horizontal flips, light gain / colour jitter and (``crop`` > 0) one random
    ``crop`` x ``crop`` window of ``rgb [B, 3, S, S]`` (0-1) with ``targets [B, S, S]``."""
    b, size = rgb.shape[0], rgb.shape[-1]
    if 0 < crop < size:
        i, j = (int(v) for v in torch.randint(0, size - crop + 1, (2,), generator=generator))
        rgb, targets = rgb[..., i:i + crop, j:j + crop], targets[..., i:i + crop, j:j + crop]
    flip = torch.rand(b, generator=generator) < 0.5
    rgb = torch.where(flip.view(b, 1, 1, 1).to(rgb.device), rgb.flip(-1), rgb)
    targets = torch.where(flip.view(b, 1, 1).to(targets.device), targets.flip(-1), targets)
    gain = 0.8 + 0.4 * torch.rand(b, 1, 1, 1, generator=generator)
    tint = 0.92 + 0.16 * torch.rand(b, 3, 1, 1, generator=generator)
    return (rgb * (gain * tint).to(rgb.device)).clamp_(0.0, 1.0), targets


def loss_targets(targets: torch.Tensor, stride: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Packed ``targets [B, S, S]`` -> (class ``[B, S/k, S/k]``, boundary ``float [B, S/k,
    S/k]``) at ``stride`` k: the class of each k x k block's first pixel, and a boundary
    wherever any pixel of the block is one (seams are one pixel wide)."""
    classes = targets[:, ::stride, ::stride] & (BOUNDARY_BIT - 1)
    boundary = ((targets & BOUNDARY_BIT) > 0).float()
    if stride > 1:
        boundary = F.max_pool2d(boundary[:, None], stride, stride)[:, 0]
    return classes, boundary


def loss_terms(logits: torch.Tensor, targets: torch.Tensor, weights: torch.Tensor,
               settings: TrainSettings) -> tuple[torch.Tensor, torch.Tensor]:
    """(type loss, boundary loss) of ``logits [B, C + 1, S/k, S/k]`` (k =
    ``settings.loss_stride``; the network's ``full_size=False`` output for k = 2) against
    packed ``targets [B, S, S]`` (int64)."""
    classes, boundary = loss_targets(targets, settings.loss_stride)
    if logits.shape[-2:] != classes.shape[-2:]:
        raise ValueError(f'logits {tuple(logits.shape)} do not match the targets at stride '
                         f'{settings.loss_stride}: {tuple(classes.shape)}')
    ce = F.cross_entropy(logits[:, :N_CLASSES], classes, weight=weights)
    pos = torch.tensor(settings.boundary_pos_weight, device=logits.device)
    bce = F.binary_cross_entropy_with_logits(logits[:, N_CLASSES], boundary, pos_weight=pos)
    return ce, bce


def _batch(frames: Frames, pick: np.ndarray, device: torch.device
           ) -> tuple[torch.Tensor, torch.Tensor]:
    rgb = torch.from_numpy(frames.rgb[pick]).to(device).permute(0, 3, 1, 2).float().div_(255.0)
    targets = torch.from_numpy(frames.targets[pick]).to(device).long()
    return rgb, targets


def selection_score(report: dict[str, Any]) -> float:
    """What chooses among checkpoints: the mean of AP50 (large), AP50 (small) and mIoU."""
    vals = [report.get(k) for k in ('ap50_large', 'ap50_small', 'miou')]
    return float(np.mean([v for v in vals if v is not None] or [0.0]))


def calibrate(segmenter: Segmenter, frames: Frames, stream: TextSink | None = None
              ) -> tuple[np.ndarray, Accumulator]:
    """Fit the confidence calibration on ``frames`` (held-out floor plans); returns the
    weights and the matches (whose features were measured before calibration)."""
    acc = evaluate(segmenter, frames, stream=stream, label='calibrate')
    feats = np.concatenate(acc.features) if acc.features else np.zeros((0, len(FEATURES)))
    _, _, correct = acc.stacked()
    weights = fit_calibration(feats, correct)
    acc.confidences = [confidences(f, weights) for f in acc.features]
    return weights, acc


def train(train_frames: Frames, validation: Frames, settings: TrainSettings,
          device: str = 'cpu', stream: TextSink | None = None,
          init: dict[str, torch.Tensor] | None = None) -> TrainResult:
    """Train a segmenter on ``train_frames``, choose among checkpoints on ``validation`` (held-out
    train floor plans, with ids) and calibrate its confidences there. ``init``: the weights to
    start from (a warm start from an earlier checkpoint of the same sizes), else random."""
    torch.manual_seed(settings.seed)
    rng = np.random.default_rng(settings.seed)
    generator = torch.Generator().manual_seed(settings.seed)
    dev = torch.device(device)
    size = int(train_frames.rgb.shape[1])
    net = SegmenterNet(SegmenterConfig(N_CLASSES, settings.widths, size))
    if init is not None:
        net.load_state_dict(init)
    net = net.to(dev)
    if dev.type == 'cpu':
        net = net.memory_format(True)
    weights = torch.from_numpy(class_weights(train_frames.targets, settings.class_weight_power,
                                             settings.max_class_weight, seed=settings.seed))
    weights = weights.to(dev)
    opt = torch.optim.AdamW(net.parameters(), lr=settings.lr, weight_decay=settings.weight_decay)
    budget_s, wall_budget_s = settings.max_minutes * 60.0, settings.max_wall_minutes * 60.0
    clock: Callable[[], float] = time.process_time if settings.clock == 'cpu' else time.monotonic
    wall = time.monotonic
    pending = sorted(settings.checkpoints_at)
    selection = _subset(validation, settings.selection_frames)
    result = TrainResult(net, PRIOR_CALIBRATION.copy())
    best_state: dict[str, torch.Tensor] | None = None
    best_score = -1.0
    out = stream if stream is not None else NullStream()
    bar = Progress(1000, 'train', stream=out)
    start, wall_start = clock(), wall()
    step, progress, smooth = 0, 0.0, None
    while progress < 1.0:
        lr = learning_rate(settings, progress)
        for group in opt.param_groups:
            group['lr'] = lr
        pick = rng.integers(0, len(train_frames), size=settings.batch)
        rgb, targets = augment(*_batch(train_frames, pick, dev), generator, settings.crop)
        if dev.type == 'cpu':
            rgb = rgb.contiguous(memory_format=torch.channels_last)
        net.train()
        ce, bce = loss_terms(net(rgb, full_size=settings.loss_stride == 1), targets, weights,
                             settings)
        loss = ce + settings.boundary_weight * bce
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        step += 1
        value = float(loss.detach())
        smooth = value if smooth is None else 0.98 * smooth + 0.02 * value
        progress = max(step / settings.steps, (clock() - start) / budget_s,
                       (wall() - wall_start) / wall_budget_s)
        done = min(int(progress * 1000), 1000)
        bar.update(done - bar.done, postfix=f'step {step} loss {smooth:.3f} lr {lr:.2e}')
        while pending and progress >= pending[0]:
            at = pending.pop(0)
            report = evaluate(Segmenter(net, result.calibration, device), selection).report()
            score = selection_score(report)
            result.history.append({'progress': round(progress, 3), 'step': step,
                                   'seconds': round(clock() - start, 1),
                                   'wall_seconds': round(wall() - wall_start, 1),
                                   'loss': round(smooth, 4), 'score': round(score, 4),
                                   'ap50_large': report['ap50_large'],
                                   'ap50_small': report['ap50_small'], 'miou': report['miou'],
                                   'at': at})
            if score > best_score:
                best_score = score
                best_state = copy.deepcopy(net.state_dict())
            net.train()
    bar.close(f'{step} steps, {step * settings.batch} images, {clock() - start:.0f} s '
              f'({settings.clock} clock), {wall() - wall_start:.0f} s wall clock')
    if best_state is not None:
        net.load_state_dict(best_state)
    result.steps, result.images = step, step * settings.batch
    result.seconds = round(clock() - start, 1)
    result.wall_seconds = round(wall() - wall_start, 1)
    seg = Segmenter(net, result.calibration, device)
    result.calibration, acc = calibrate(seg, validation, stream)
    result.validation = acc.report()
    result.net = net.to('cpu').memory_format(False)
    return result


def _subset(frames: Frames, limit: int) -> Frames:
    """At most ``limit`` frames spread evenly over ``frames``."""
    if len(frames) <= limit:
        return frames
    pick = np.linspace(0, len(frames) - 1, limit).round().astype(np.int64)
    ids = frames.ids[pick] if frames.ids is not None else None
    return Frames(frames.rgb[pick], frames.targets[pick], ids,
                  [frames.floor_plans[i] for i in pick])
