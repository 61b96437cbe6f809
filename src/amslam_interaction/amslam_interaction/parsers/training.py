"""Training both parsers from scratch on CPU (the paper's recipe).

Adam, learning rate 1e-3, constant for the first half of the steps and then linearly decayed to
0; 10 epochs; summed cross-entropy over the decoding steps with teacher forcing (the target
parser's target step sees the true container); the epoch with the best accuracy on the
development split is kept: mean of navigation and type accuracy for the subgoal parser,
target-and-container accuracy for the target parser. Trained on ``alfred_train`` only.
"""

from __future__ import annotations

import math
import os
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import torch
from torch import Tensor, nn

from amslam_common.progress import Progress

from .inference import NAV_CLASSES, LoadedParser
from .labels import NO_CONTAINER, SUBGOAL_TYPES
from .model import ParserConfig, ParserNet, count_parameters
from .tokenizer import SPECIALS, Vocabulary


@dataclass
class TrainSettings:
    """Optimisation settings (defaults: the paper's, with small-model sizes)."""

    epochs: int = 10
    batch_size: int = 128
    lr: float = 1e-3
    word_dropout: float = 0.1  # input words replaced by <unk> while training (typos, rare words)
    label_smoothing: float = 0.0
    tokenizer: str = 'words'  # the vocabulary's scheme (tokenizer.SCHEMES)
    seed: int = 0
    threads: int = 2
    model: dict[str, Any] = field(default_factory=dict)  # ParserConfig overrides

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class Task:
    """What one parser reads and predicts."""

    name: str
    step_names: list[list[str]]
    uses_next: bool

    def arrays(self, rows: Sequence[Any]) -> tuple[list[str], list[str] | None, Tensor]:
        """Texts, next texts (or None) and label ids [N, S] of examples."""
        index = [{n: i for i, n in enumerate(names)} for names in self.step_names]
        if self.uses_next:
            labels = [[index[0][r.container], index[1][r.target]] for r in rows]
            return [r.text for r in rows], [r.next_text for r in rows], torch.tensor(labels)
        labels = [[int(r.is_navigation), index[1][r.subgoal_type]] for r in rows]
        return [r.text for r in rows], None, torch.tensor(labels)


def subgoal_task() -> Task:
    return Task('subgoal_parser', [list(NAV_CLASSES), list(SUBGOAL_TYPES)], uses_next=False)


def target_task(objects: Sequence[str]) -> Task:
    return Task('target_parser', [[NO_CONTAINER, *objects], list(objects)], uses_next=True)


def lr_factor(step: int, total: int) -> float:
    """1 for the first half of training, then linear to 0 at ``total``."""
    half = total / 2
    return 1.0 if step < half else max(0.0, (total - step) / (total - half))


def _batches(lengths: Sequence[int], batch_size: int, rng: random.Random) -> list[list[int]]:
    """Shuffled batches of indices of similar lengths (less padding)."""
    order = list(range(len(lengths)))
    rng.shuffle(order)
    pool = batch_size * 50
    batches: list[list[int]] = []
    for start in range(0, len(order), pool):
        chunk = sorted(order[start:start + pool], key=lambda i: lengths[i])
        batches += [chunk[k:k + batch_size] for k in range(0, len(chunk), batch_size)]
    rng.shuffle(batches)
    return batches


def _drop_words(ids: Tensor, p: float, generator: torch.Generator) -> Tensor:
    if p <= 0:
        return ids
    special = ids < len(SPECIALS)
    drop = (torch.rand(ids.shape, generator=generator) < p) & ~special
    return ids.masked_fill(drop, 1)  # UNK_ID


def _load_average() -> list[float] | None:
    """The host's 1, 5 and 15 minute load averages when training ends (None where unknown)."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return None


def fit(task: Task, train_rows: Sequence[Any], vocab: Vocabulary,
        select: Callable[[LoadedParser], tuple[float, dict[str, float]]],
        settings: TrainSettings, label: str = '') -> tuple[ParserNet, dict[str, Any]]:
    """Train a fresh ParserNet; returns the best-on-dev model and a training record."""
    torch.manual_seed(settings.seed)
    rng = random.Random(settings.seed)
    generator = torch.Generator().manual_seed(settings.seed)
    torch.set_num_threads(settings.threads)
    config = ParserConfig(vocab_size=len(vocab),
                          step_classes=[len(n) for n in task.step_names], **settings.model)
    model = ParserNet(config)
    texts, next_texts, labels = task.arrays(train_rows)
    encoded = [vocab.encode_pair(t, None if next_texts is None else next_texts[k], config.max_len)
               for k, t in enumerate(texts)]
    lengths = [len(ids) for ids, _ in encoded]
    optimiser = torch.optim.Adam(model.parameters(), lr=settings.lr)
    steps_per_epoch = math.ceil(len(train_rows) / settings.batch_size)
    total = steps_per_epoch * settings.epochs
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimiser, lambda s: lr_factor(s, total))
    loss_fn = nn.CrossEntropyLoss(label_smoothing=settings.label_smoothing)
    best_score, best_state, history = -1.0, None, []
    start, cpu_start = time.monotonic(), time.process_time()
    for epoch in range(settings.epochs):
        model.train()
        bar = Progress(steps_per_epoch, f'{label} epoch {epoch + 1}/{settings.epochs}')
        running = 0.0
        for step, batch in enumerate(_batches(lengths, settings.batch_size, rng)):
            rows = [encoded[i] for i in batch]
            width = max(len(ids) for ids, _ in rows)
            ids = torch.zeros(len(rows), width, dtype=torch.long)
            segs = torch.zeros(len(rows), width, dtype=torch.long)
            for k, (r_ids, r_segs) in enumerate(rows):
                ids[k, :len(r_ids)] = torch.tensor(r_ids)
                segs[k, :len(r_segs)] = torch.tensor(r_segs)
            ids = _drop_words(ids, settings.word_dropout, generator)
            y = labels[batch]
            logits = model(ids, segs, y)
            loss = sum(loss_fn(lg, y[:, s]) for s, lg in enumerate(logits))
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            scheduler.step()
            running = loss.item() if step == 0 else 0.98 * running + 0.02 * loss.item()
            bar.update(1, f'loss {running:.3f}')
        model.eval()
        score, metrics = select(LoadedParser(model, vocab, task.step_names, {}, task.uses_next))
        record = {'epoch': epoch + 1, 'train_loss': round(running, 4), 'dev_score': score,
                  'dev': metrics, 'elapsed_s': round(time.monotonic() - start, 1),
                  'cpu_s': round(time.process_time() - cpu_start, 1)}
        history.append(record)
        improved = score > best_score
        if improved:
            best_score = score
            best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
        bar.close(f'{label} epoch {epoch + 1}: dev score {score:.4f}'
                  f'{" (best)" if improved else ""} {metrics}')
    assert best_state is not None
    model.load_state_dict(best_state)
    model.eval()
    best_epoch = max(history, key=lambda r: float(r['dev_score']))['epoch']  # type: ignore[arg-type]
    info = {'train_seconds': round(time.monotonic() - start, 1),
            'train_cpu_seconds': round(time.process_time() - cpu_start, 1),
            'host_load_average': _load_average(), 'best_epoch': best_epoch,
            'history': history, 'parameters': count_parameters(model),
            'n_train_examples': len(train_rows), 'settings': settings.to_dict()}
    return model, info

