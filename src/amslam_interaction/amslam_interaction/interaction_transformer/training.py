"""Training the object interaction transformer on the interaction dataset (imitation at the
subgoal level).

    python -m amslam_interaction.interaction_transformer train
        [--data data/interaction/alfred_train] [--out DIR] [--max-minutes 40]
        [--threads 1] [--device cpu|cuda] [--set KEY=VALUE ...]

One example is one recorded subgoal with one of its instructions (each epoch draws one of the
record's annotations at random), all its steps scored at once with teacher forcing:
cross-entropy of the next action (``End`` included) and, at the steps that act, of the object
type (the type head given the expert's action). AdamW, 3 % warm-up then cosine decay; the
schedule runs over ``epochs`` or ``--max-minutes`` of wall-clock time, whichever ends first
(progress is the larger of the two fractions, so a run cut by the clock still decays and ends on
time). Frames are jittered (a shift of up to 4 pixels, gain and tint) while training. The
records of the held-out train floor plans (the segmenter's, :data:`HELD_OUT_FLOOR_PLANS`) choose
the checkpoint: it is scored at 50, 75 and 100 % of the run and the best subgoal accuracy (every
step's action and type right) is kept. alfred_dev_unseen is never read here.
"""

from __future__ import annotations

import math
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from amslam_common.progress import NullStream, Progress, TextSink
from amslam_interaction.parsers.tokenizer import Vocabulary

from .data import Subgoals, make_batch
from .features import END_INDEX
from .model import InteractionTransformer, TransformerConfig

HELD_OUT_FLOOR_PLANS: frozenset[str] = frozenset({
    'FloorPlan12', 'FloorPlan24', 'FloorPlan211', 'FloorPlan224',
    'FloorPlan313', 'FloorPlan323', 'FloorPlan413', 'FloorPlan423',
})
"""Train floor plans held out for choosing the checkpoint (the segmenter's held-out plans:
``amslam_mapping.segmenter.data.VALIDATION_FLOOR_PLANS``, two of each room type)."""
SCORE_POINTS = (0.5, 0.75, 1.0)


@dataclass(frozen=True)
class TrainSettings:
    """Training settings (``--set KEY=VALUE`` overrides any; recorded in the sidecar)."""

    epochs: int = 8
    batch_size: int = 32
    lr: float = 1e-3
    weight_decay: float = 1e-2
    warmup: float = 0.03
    type_weight: float = 1.0
    label_smoothing: float = 0.05
    word_dropout: float = 0.05
    min_count: int = 2
    tokenizer_scheme: str = 'folded'
    max_minutes: float = 40.0
    seed: int = 0
    threads: int = 1
    device: str = 'cpu'


def parse_overrides(pairs: Sequence[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``KEY=VALUE`` pairs -> (TrainSettings overrides, TransformerConfig overrides for
    ``model.KEY``); ValueError names the known keys."""
    settings = {f.name: f.type for f in fields(TrainSettings)}
    model = {f.name: f.type for f in fields(TransformerConfig)}
    out: tuple[dict[str, Any], dict[str, Any]] = ({}, {})
    for pair in pairs:
        key, _, value = pair.partition('=')
        target, known = (out[1], model) if key.startswith('model.') else (out[0], settings)
        name = key.removeprefix('model.')
        if name not in known or not value:
            raise ValueError(f'unknown or empty setting {pair!r}; known: '
                             f"{', '.join(settings)}, model.{', model.'.join(model)}")
        kind = str(known[name])
        target[name] = (int(value) if kind == 'int' else float(value) if kind == 'float'
                        else tuple(int(v) for v in value.split(',')) if 'tuple' in kind
                        else value)
    return out


def jitter(frames: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``uint8 [N, S, S, 3]`` -> a copy shifted by up to 4 pixels (edge padded), with a random
    gain in [0.8, 1.2] and a per-channel tint in [0.93, 1.07]."""
    n, s = frames.shape[0], frames.shape[1]
    pad = np.pad(frames, ((0, 0), (4, 4), (4, 4), (0, 0)), mode='edge')
    shifts = rng.integers(0, 9, size=(n, 2))
    out = np.stack([pad[k, dy:dy + s, dx:dx + s] for k, (dy, dx) in enumerate(shifts)]
                   ).astype(np.float32)
    out *= rng.uniform(0.8, 1.2, size=(n, 1, 1, 1)) * rng.uniform(0.93, 1.07, size=(n, 1, 1, 3))
    return np.clip(out, 0, 255).astype(np.uint8)


def lr_factor(progress: float, warmup: float) -> float:
    """Warm-up to 1 over ``warmup`` of the run, then cosine to 0 at ``progress`` 1."""
    if progress < warmup:
        return (progress + 1e-3) / warmup
    return 0.5 * (1 + math.cos(math.pi * min((progress - warmup) / (1 - warmup), 1.0)))


def losses(model: InteractionTransformer, batch: Any, settings: TrainSettings
           ) -> tuple[torch.Tensor, dict[str, float]]:
    """The summed loss of a batch and its parts."""
    actions, types = model(batch.words, batch.frames, batch.prev_action, batch.prev_type,
                           batch.steps, action=batch.action)
    steps = batch.steps
    acts = steps & (batch.action != END_INDEX)
    ce = nn.functional.cross_entropy
    la = ce(actions[steps], batch.action[steps], label_smoothing=settings.label_smoothing)
    lt = ce(types[acts], batch.object_type[acts], label_smoothing=settings.label_smoothing)
    return la + settings.type_weight * lt, {'action': float(la.detach()),
                                                  'type': float(lt.detach())}


def drop_words(words: torch.Tensor, p: float, generator: torch.Generator) -> torch.Tensor:
    """Replace each real word (not <cls>/<sep>/padding) by <unk> with probability ``p``."""
    if p <= 0:
        return words
    hit = (torch.rand(words.shape, generator=generator) < p) & (words > 3)
    return words.masked_fill(hit, 1)


@torch.inference_mode()
def score(model: InteractionTransformer, data: Subgoals, vocab: Vocabulary,
          device: torch.device, batch_size: int = 64) -> dict[str, Any]:
    """Teacher-forced metrics on every (record, instruction) pair: ``action`` (step accuracy),
    ``type`` (type accuracy at acting steps), ``subgoal`` (every step's action and type right),
    and ``subgoal`` by subgoal type; ``n`` examples."""
    was_training = model.training
    model.eval()
    examples = data.examples()
    hits: dict[str, list[float]] = defaultdict(list)
    for k in range(0, len(examples), batch_size):
        batch = make_batch(data, vocab, examples[k:k + batch_size]).to(device)
        actions, types = model(batch.words, batch.frames, batch.prev_action, batch.prev_type,
                               batch.steps)
        a_ok = (actions.argmax(-1) == batch.action) | ~batch.steps
        acting = batch.steps & (batch.action != END_INDEX)
        t_ok = (types.argmax(-1) == batch.object_type) | ~acting
        hits['action'] += a_ok[batch.steps].float().tolist()
        hits['type'] += t_ok[acting].float().tolist()
        whole = (a_ok & t_ok).all(dim=1).float().tolist()
        hits['subgoal'] += whole
        for r, ok in zip(batch.record, whole, strict=True):
            hits['subgoal/' + data.meta[r]['type']].append(ok)
    model.train(was_training)  # the mode it came in (the shipped model stays in eval)
    out: dict[str, Any] = {'action': 0.0, 'type': 0.0, 'subgoal': 0.0}
    out.update({key: round(float(np.mean(v)), 4) for key, v in sorted(hits.items())})
    out['n'] = len(examples)
    return out


@dataclass
class TrainResult:
    model: InteractionTransformer
    vocab: Vocabulary
    history: list[dict[str, Any]]
    best: dict[str, Any]
    seconds: float
    steps: int
    settings: TrainSettings
    config: TransformerConfig


def train(train_data: Subgoals, held_out: Subgoals, settings: TrainSettings,
          model_overrides: dict[str, Any] | None = None,
          stream: TextSink | None = None) -> TrainResult:
    """Train on ``train_data``, choose on ``held_out``; see the module docstring."""
    torch.set_num_threads(settings.threads)
    torch.manual_seed(settings.seed)
    rng = np.random.default_rng(settings.seed)
    generator = torch.Generator().manual_seed(settings.seed)
    device = torch.device(settings.device)
    texts = [t for m in train_data.meta for t in m['instructions']]
    vocab = Vocabulary.build(texts, settings.min_count, settings.tokenizer_scheme)
    config = replace(TransformerConfig(vocab_size=len(vocab),
                                       frame_size=int(train_data.frame.shape[1])),
                     **(model_overrides or {}))
    model = InteractionTransformer(config).to(device)
    opt = torch.optim.AdamW(model.parameters(), lr=settings.lr,
                            weight_decay=settings.weight_decay)
    per_epoch = math.ceil(len(train_data) / settings.batch_size)
    total = per_epoch * settings.epochs
    budget_s = settings.max_minutes * 60.0
    bar = Progress(total, 'train', stream=stream if stream is not None else None)
    t0 = time.monotonic()
    history: list[dict[str, Any]] = []
    best: dict[str, Any] = {'subgoal': -1.0}
    best_state: dict[str, torch.Tensor] = {}
    points = list(SCORE_POINTS)
    step = 0
    progress = 0.0
    while progress < 1.0:
        order = rng.permutation(len(train_data))
        for k in range(0, len(order), settings.batch_size):
            chosen = [int(r) for r in order[k:k + settings.batch_size]]
            examples = [(r, int(rng.integers(len(train_data.meta[r]['instructions']))))
                        for r in chosen]
            batch = _augmented_batch(train_data, vocab, examples, rng)
            batch.words = drop_words(batch.words, settings.word_dropout, generator)
            batch = batch.to(device)
            for group in opt.param_groups:
                group['lr'] = settings.lr * lr_factor(progress, settings.warmup)
            loss, parts = losses(model, batch, settings)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            opt.step()
            step += 1
            progress = max(step / total, (time.monotonic() - t0) / budget_s)
            bar.update(1, f"loss {parts['action']:.3f} + {parts['type']:.3f} "
                          f'lr {opt.param_groups[0]["lr"]:.2e}')
            while points and progress >= points[0] - 1e-9:
                point = points.pop(0)
                metrics = score(model, held_out, vocab, device)
                entry = {'progress': point, 'step': step,
                         'minutes': round((time.monotonic() - t0) / 60, 2), **metrics}
                history.append(entry)
                bar.update(0, f"held-out subgoal {metrics['subgoal']:.3f}")
                if metrics['subgoal'] > best['subgoal']:
                    best = entry
                    best_state = {n: v.detach().clone() for n, v in model.state_dict().items()}
            if progress >= 1.0:
                break
    bar.close()
    if best_state:
        model.load_state_dict(best_state)
    return TrainResult(model.eval(), vocab, history, best, time.monotonic() - t0, step,
                       settings, config)


def _augmented_batch(data: Subgoals, vocab: Vocabulary, examples: list[tuple[int, int]],
                     rng: np.random.Generator) -> Any:
    batch = make_batch(data, vocab, examples)
    frames = batch.frames.numpy()
    b, t = frames.shape[:2]
    flat = frames.reshape(b * t, *frames.shape[2:])
    batch.frames = torch.from_numpy(jitter(flat, rng).reshape(frames.shape))
    return batch


def settings_dict(settings: TrainSettings) -> dict[str, Any]:
    return asdict(settings)


__all__ = ['HELD_OUT_FLOOR_PLANS', 'NullStream', 'TrainResult', 'TrainSettings', 'parse_overrides',
           'score', 'train']


def _git_commit() -> str:
    import subprocess

    try:
        return subprocess.run(['git', 'rev-parse', 'HEAD'], capture_output=True, text=True,
                              check=False, cwd=Path(__file__).parent).stdout.strip()
    except OSError:
        return ''


def train_command(data_root: Path, out: Path, settings: TrainSettings,
                  model_overrides: dict[str, Any] | None = None,
                  limit_shards: int | None = None) -> dict[str, Any]:
    """``train``: read ``data_root``, train, write the checkpoint (float16), its fixed sample
    and its sidecar under ``out``; the sidecar's summary."""
    import datetime
    import hashlib
    import json
    import sys

    from . import checkpoint
    from .data import load_subgoals
    from .fixed_sample import answers, sample_batch, sample_path, write_sample

    t_load = time.monotonic()
    index_text = (data_root / 'index.json').read_text()  # the shards as they were read
    data = load_subgoals(data_root, limit_shards)
    train_data, held_out = data.split_by_floor_plan(HELD_OUT_FLOOR_PLANS)
    if not len(held_out) or not len(train_data):
        raise ValueError(f'{data_root}: {len(train_data)} training and {len(held_out)} held-out '
                         f'records (held-out floor plans {sorted(HELD_OUT_FLOOR_PLANS)}); '
                         'record more trajectories')
    load_s = time.monotonic() - t_load
    result = train(train_data, held_out, settings, model_overrides)
    checkpoint.round_trip_float16(result.model)
    device = torch.device(settings.device)
    shipped = score(result.model, held_out, result.vocab, device)
    index = json.loads(index_text)
    weights, _side = checkpoint.paths(out)
    batch = sample_batch(held_out, result.vocab)
    sidecar = {
        'command': ' '.join(['python -m amslam_interaction.interaction_transformer',
                             *sys.argv[1:]]) if sys.argv[0].endswith('__main__.py')
        else ' '.join(sys.argv),
        'git_commit': _git_commit(), 'torch': torch.__version__,
        'data': {'path': str(data_root), 'config': index['config'], 'totals': index['totals'],
                 'index_sha256': hashlib.sha256(index_text.encode()).hexdigest(),
                 'train_records': len(train_data), 'held_out_records': len(held_out),
                 'held_out_floor_plans': sorted(HELD_OUT_FLOOR_PLANS)},
        'settings': asdict(settings), 'steps': result.steps,
        'train_minutes': round(result.seconds / 60, 2), 'load_minutes': round(load_s / 60, 2),
        'history': result.history, 'best': result.best, 'held_out_float16': shipped,
        'seed': settings.seed,
        'metrics': {'selection': result.best, 'held_out_float16': shipped},
        'time': {'train_s': round(result.seconds, 1), 'load_s': round(load_s, 1),
                 'finished_utc': datetime.datetime.now(datetime.UTC).strftime(
                     '%Y-%m-%dT%H:%M:%SZ')},
        'parameters': sum(p.numel() for p in result.model.parameters()),
    }
    result.model.cpu()
    weights, side = checkpoint.save(out, result.model, result.vocab, sidecar)
    write_sample(sample_path(weights), batch)
    fixed = answers(result.model, batch)
    meta = json.loads(side.read_text())
    meta['fixed_sample'] = {'file': sample_path(weights).name, **fixed}
    side.write_text(json.dumps(meta, indent=1) + '\n')
    return {'checkpoint': str(weights), 'bytes': weights.stat().st_size, **{
        k: sidecar[k] for k in ('train_minutes', 'steps', 'best', 'held_out_float16')}}
