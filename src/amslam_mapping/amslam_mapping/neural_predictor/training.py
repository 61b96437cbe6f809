"""Training the local-map CNN: per-cell binary cross-entropy, Adam with the paper's schedule.

Loss: every channel of every cell is an independent binary target (the channels overlap: a
Sink lies in a CounterTop, and a cell may be neither object nor navigable), so the loss is the
binary cross-entropy of each ``(channel, cell)`` logit against the ground-truth patch, over
*all* 70 cells, with the cells no pixel of the group sees weighted by ``unseen_weight`` (the
ground truth there is known, and the map needs something there, e.g. the row just ahead of the
agent that the cameras cannot see, but the images hold less evidence for it). Optimiser: Adam
at ``lr``, constant for the first half of the steps, then linear decay to 0 (the paper's
schedule; its 5e-3 diverged now and then for this from-scratch encoder and learned less in the
same steps than 1e-3, docs/neural_slam.md).
Augmentation: a left-right mirror of the three frames with the patch's columns (the camera is
centred on the agent's column), and now and then one horizon slot left empty (the mapping node
may predict from fewer than 3 frames). The checkpoint kept is the one with the best
:func:`~.metrics.selection_score` on the held-out train floor plans, evaluated ``evaluations``
times over the run. A run ends after ``epochs`` or ``max_train_minutes``, whichever comes first
(:func:`fit`).
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from amslam_common.progress import NullStream, Progress

from .data import GroupSet
from .metrics import PatchMetrics, selection_score
from .model import LocalMapNet


@dataclass(frozen=True)
class TrainSettings:
    """What a training run depends on (saved in the sidecar)."""

    epochs: int = 6
    batch_size: int = 32
    lr: float = 1e-3
    decay_from: float = 0.5
    unseen_weight: float = 0.5
    flip: bool = True
    drop_frame: float = 0.1
    evaluations: int = 4
    max_validation_groups: int = 2000
    max_train_minutes: float = 24.0
    seed: int = 0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class TrainResult:
    """The kept weights, the evaluation history and the time taken."""

    state_dict: dict[str, torch.Tensor]
    best: dict[str, Any]
    history: list[dict[str, Any]] = field(default_factory=list)
    seconds: float = 0.0
    steps: int = 0


def learning_rate(progress: float, lr: float, decay_from: float) -> float:
    """``lr`` until ``progress`` (0..1) reaches ``decay_from``, then linear to 0 at 1."""
    if progress < decay_from:
        return lr
    return lr * max(1.0 - progress, 0.0) / (1.0 - decay_from)


def make_batch(groups: GroupSet, rows: np.ndarray, rng: np.random.Generator | None,
               settings: TrainSettings) -> tuple[torch.Tensor, ...]:
    """Tensors of the groups at ``rows``: ``images [B, K, 3, S, S]`` in [0, 1], ``present
    [B, K]``, ``target [B, 21, 10, 7]``, ``weight [B, 1, 10, 7]``; augmented when ``rng``."""
    images = groups.images[rows]
    present = groups.present[rows].copy()
    patch = groups.patch[rows]
    seen = groups.seen[rows]
    if rng is not None:
        if settings.flip:
            mirror = rng.random(len(rows)) < 0.5
            images = np.where(mirror[:, None, None, None, None], images[..., ::-1], images)
            patch = np.where(mirror[:, None, None, None], patch[..., ::-1], patch)
            seen = np.where(mirror[:, None, None], seen[..., ::-1], seen)
        if settings.drop_frame > 0:
            for b in np.flatnonzero(rng.random(len(rows)) < settings.drop_frame):
                slots = np.flatnonzero(present[b])
                if len(slots) > 1:
                    present[b, rng.choice(slots)] = False
    x = torch.from_numpy(np.ascontiguousarray(images)).float().div_(255.0)
    x *= torch.from_numpy(present)[:, :, None, None, None]
    weight = np.where(seen, 1.0, settings.unseen_weight).astype(np.float32)[:, None]
    return (x, torch.from_numpy(present).float(),
            torch.from_numpy(np.ascontiguousarray(patch)).float(), torch.from_numpy(weight))


def patch_loss(logits: torch.Tensor, target: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """Weighted mean binary cross-entropy over channels and cells (module docstring)."""
    w = weight.expand_as(target)
    loss = F.binary_cross_entropy_with_logits(logits, target, weight=w, reduction='sum')
    return loss / w.sum().clamp_min(1e-6)


@torch.no_grad()
def predict_groups(model: LocalMapNet, groups: GroupSet, rows: np.ndarray,
                   device: torch.device, batch_size: int = 256) -> np.ndarray:
    """Confidences ``float32 [len(rows), 21, 10, 7]`` of the groups at ``rows`` (no
    augmentation)."""
    was_training = model.training
    model.eval()
    plain = TrainSettings(unseen_weight=1.0)
    out = []
    for start in range(0, len(rows), batch_size):
        x, present, _, _ = make_batch(groups, rows[start:start + batch_size], None, plain)
        out.append(torch.sigmoid(model(x.to(device), present.to(device))).cpu().numpy())
    model.train(was_training)
    return np.concatenate(out) if out else np.zeros((0, 21, 10, 7), np.float32)


def evaluate_groups(model: LocalMapNet, groups: GroupSet, rows: np.ndarray,
                    device: torch.device) -> dict[str, Any]:
    """:class:`~.metrics.PatchMetrics` summary of the groups at ``rows``."""
    metrics = PatchMetrics()
    for start in range(0, len(rows), 1024):
        chunk = rows[start:start + 1024]
        metrics.add(predict_groups(model, groups, chunk, device), groups.patch[chunk],
                    groups.seen[chunk])
    return metrics.summary()


def _validation_rows(rows: np.ndarray, limit: int) -> np.ndarray:
    if len(rows) <= limit:
        return rows
    return rows[np.linspace(0, len(rows) - 1, limit).round().astype(np.int64)]


def fit(model: LocalMapNet, groups: GroupSet, train_rows: np.ndarray, val_rows: np.ndarray,
        settings: TrainSettings, device: torch.device, show_progress: bool = True,
        log: Callable[[str], None] | None = None) -> TrainResult:
    """Train ``model`` on ``train_rows`` of ``groups``; keep the best state on ``val_rows``.

    Progress runs from 0 to 1 over ``epochs`` passes, or over ``max_train_minutes`` of wall
    time when that comes first (the machine is shared: the time a step takes varies), so the
    schedule (constant, then linear decay from ``decay_from``) always completes. The held-out
    groups are evaluated when progress passes each of ``evaluations`` even fractions.
    """
    rng = np.random.default_rng(settings.seed)
    torch.manual_seed(settings.seed)
    model.to(device).train()
    optimiser = torch.optim.Adam(model.parameters(), lr=settings.lr)
    per_epoch = max(len(train_rows) // settings.batch_size, 1)
    total = per_epoch * settings.epochs
    budget_s = settings.max_train_minutes * 60.0
    val_rows = _validation_rows(val_rows, settings.max_validation_groups)
    result = TrainResult({}, {'score': -1.0})
    start, step, evaluated = time.monotonic(), 0, 0
    bar = Progress(1000, 'training (progress per mille)',
                   stream=None if show_progress else NullStream())
    running: float | None = None
    order = np.zeros(0, dtype=np.int64)
    progress = 0.0
    while progress < 1.0:
        k = step % per_epoch
        if k == 0:
            order = rng.permutation(train_rows)
        lr = learning_rate(progress, settings.lr, settings.decay_from)
        for group in optimiser.param_groups:
            group['lr'] = lr
        x, present, target, weight = (t.to(device) for t in make_batch(
            groups, order[k * settings.batch_size:(k + 1) * settings.batch_size], rng, settings))
        loss = patch_loss(model(x, present), target, weight)
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
        step += 1
        value = float(loss.detach())
        running = value if running is None else 0.98 * running + 0.02 * value
        elapsed = time.monotonic() - start
        progress = max(step / total, elapsed / budget_s if budget_s > 0 else 0.0)
        bar.update(min(int(progress * 1000), 1000) - bar.done,
                   f'step {step} epoch {step / per_epoch:.2f} loss {running:.4f} lr {lr:.2e}')
        if len(val_rows) and progress >= (evaluated + 1) / settings.evaluations - 1e-9:
            evaluated = int(progress * settings.evaluations + 1e-9)
            entry = _evaluate(model, groups, val_rows, device, step, step / per_epoch, running,
                              start)
            result.history.append(entry)
            if log is not None:
                log(f"step {step}: validation mean IoU {entry['score']:.4f} (navigable accuracy "
                    f"{entry['validation']['all_cells']['navigable_accuracy']:.4f})")
            if entry['score'] > result.best['score']:
                result.best = entry
                result.state_dict = copy.deepcopy(
                    {name: v.detach().cpu() for name, v in model.state_dict().items()})
    bar.close()
    if not result.state_dict:  # no validation groups: keep the last state
        result.state_dict = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
    result.seconds = time.monotonic() - start
    result.steps = step
    return result


def _evaluate(model: LocalMapNet, groups: GroupSet, rows: np.ndarray, device: torch.device,
              step: int, epoch: float, loss: float | None, start: float) -> dict[str, Any]:
    summary = evaluate_groups(model, groups, rows, device)
    return {'step': step, 'epoch': round(epoch, 3),
            'loss': round(loss, 5) if loss is not None else None,
            'score': round(selection_score(summary), 5),
            'seconds': round(time.monotonic() - start, 1), 'validation': summary}
