"""Training the multimodal exploration transformer on the exploration dataset.

    python -m amslam_exploration.learning train [--data data/exploration/alfred_train]
        [--out src/amslam_exploration/amslam_exploration/checkpoints] [--epochs 12]
        [--budget-min 45] [--threads 1] [--device cpu] [--seed 0]

Imitation learning, one sample per navigation subgoal (all its steps scored at once with teacher
forcing). Adam, lr 1e-3, constant for the first half of the steps and then linear to 0 (the
paper's schedule); cross-entropy over the policy steps (injected steps are never targets).
Each segment takes one of its trajectory's annotations at random per epoch (ALFRED has about 3
per trajectory). The ablations run on one model: during training the language is removed from a
segment with ``p_no_language``, the next instruction with ``p_no_next``, and the explored area
with ``p_no_explored`` (modality dropout), so that the switches of ``policy: multimodal`` turn a
branch off at inference. Segments of :data:`~.segments.SELECTION_FLOOR_PLANS` are held out to
choose the epoch (next-action accuracy).

``--budget-min``: every 10 optimiser steps the total number of steps is cut to what fits the
budget at the pace so far (selection evaluations counted; it only ever shrinks). The lr schedule,
constant then linear to 0, is laid over the current total, so a cut run still decays; the last
epoch may be partial; the sidecar records the steps run.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from amslam_common.progress import Progress
from amslam_exploration.multimodal import checkpoint
from amslam_exploration.multimodal.features import (
    ACTIONS,
    MAX_LANGUAGE_TOKENS,
    START,
    STOP_INDEX,
    encode_language,
)
from amslam_exploration.multimodal.model import Batch, ExplorationTransformer, ModelConfig
from amslam_interaction.parsers.tokenizer import CLS_ID, SEP_ID, Vocabulary

from .segments import SELECTION_FLOOR_PLANS, load_shard, shard_paths


@dataclass(frozen=True)
class TrainSettings:
    """Training settings (``--set KEY=VALUE`` overrides any; recorded in the sidecar)."""

    epochs: int = 12
    batch_size: int = 32
    lr: float = 1e-3
    weight_decay: float = 0.0
    label_smoothing: float = 0.0
    stop_weight: float = 1.0
    p_no_language: float = 0.1
    p_no_next: float = 0.15
    p_no_explored: float = 0.1
    max_steps: int = 64
    seed: int = 0
    min_count: int = 2
    tokenizer_scheme: str = 'folded'
    budget_min: float = 45.0
    threads: int = 1
    device: str = 'cpu'


@dataclass
class Segments:
    """The navigation segments of a rendered split, in memory.

    Step arrays (N steps): ``frame`` uint8 [N, S, S, 3], ``explored`` uint8 [N, G, G],
    ``action``, ``prev_action`` int64 [N], ``last_success`` bool [N]. Segment arrays (M):
    ``start``, ``length``, ``trajectory``, ``subgoal``, ``target_visible`` (the expert's end
    sees the target). ``trajectories``: per trajectory its metadata (floor plan, annotations).
    """

    frame: np.ndarray
    explored: np.ndarray
    action: np.ndarray
    prev_action: np.ndarray
    last_success: np.ndarray
    start: np.ndarray
    length: np.ndarray
    trajectory: np.ndarray
    subgoal: np.ndarray
    target_visible: np.ndarray
    trajectories: list[dict[str, Any]]

    def language(self, m: int, annotation: int) -> tuple[str, str | None]:
        """(instruction, next instruction) of segment ``m`` in one annotation."""
        anns = self.trajectories[int(self.trajectory[m])]['annotations']
        texts = anns[annotation % len(anns)]['instructions'] if anns else []
        k = int(self.subgoal[m])
        current = texts[k] if k < len(texts) else ''
        following = texts[k + 1] if k + 1 < len(texts) else None
        return current, following

    def n_annotations(self, m: int) -> int:
        return max(1, len(self.trajectories[int(self.trajectory[m])]['annotations']))

    def floor_plan(self, m: int) -> str:
        return str(self.trajectories[int(self.trajectory[m])]['floor_plan'])

    def instructions(self) -> list[str]:
        return [t for meta in self.trajectories for a in meta['annotations']
                for t in a['instructions']]


def load_segments(root: Path | Sequence[Path], limit_shards: int | None = None) -> Segments:
    """Concatenate the shards of a rendered split folder, or of several (the expert's dataset
    and the DAgger data beside it); ``limit_shards``: the first N shards over them all."""
    roots = [root] if isinstance(root, Path) else list(root)
    parts = [load_shard(p) for p in [q for r in roots for q in shard_paths(r)][:limit_shards]]
    cat = {k: np.concatenate([s.arrays[k] for s in parts]) for k in (
        'frame', 'explored', 'action', 'prev_action', 'last_success')}
    starts, lengths, trajs, subgoals, visible = [], [], [], [], []
    meta: list[dict[str, Any]] = []
    step_offset = 0
    for s in parts:
        a = s.arrays
        starts.append(a['seg_start'] + step_offset)
        lengths.append(a['seg_length'])
        trajs.append(a['seg_trajectory'] + len(meta))
        subgoals.append(a['seg_subgoal'])
        visible.append(a['seg_target_visible'])
        meta += s.trajectories
        step_offset += len(a['action'])
    return Segments(cat['frame'], cat['explored'], cat['action'].astype(np.int64),
                    cat['prev_action'].astype(np.int64), cat['last_success'],
                    np.concatenate(starts).astype(np.int64), np.concatenate(lengths).astype(
                        np.int64), np.concatenate(trajs), np.concatenate(subgoals),
                    np.concatenate(visible), meta)


@dataclass(frozen=True)
class Modalities:
    """Which inputs a segment gets: language ``'full'`` / ``'partial'`` / ``'none'``, and the
    explored area."""

    language: str = 'full'
    explored: bool = True


def language_ids(vocab: Vocabulary, current: str, following: str | None,
                 language: str) -> list[int]:
    if language == 'none':
        return [CLS_ID, SEP_ID]
    ids, _ = encode_language(vocab, current, following, use_next=language == 'full')
    return ids


def collate(data: Segments, items: list[tuple[int, int, Modalities]], vocab: Vocabulary,
            max_steps: int) -> Batch:
    """A batch of (segment, annotation, modalities), padded (steps cut to ``max_steps``)."""
    b = len(items)
    lengths = [min(int(data.length[m]), max_steps) for m, _, _ in items]
    t = max(lengths)
    langs, segs = [], []
    for m, ann, mods in items:
        current, following = data.language(m, ann)
        ids = language_ids(vocab, current, following, mods.language)
        if mods.language == 'none':
            seg = [0, 0]
        else:
            _, seg = encode_language(vocab, current, following, mods.language == 'full')
        langs.append(ids)
        segs.append(seg)
    n_lang = max(len(x) for x in langs)
    lang_ids = torch.zeros(b, n_lang, dtype=torch.long)
    lang_seg = torch.zeros(b, n_lang, dtype=torch.long)
    size = data.frame.shape[1]
    g = data.explored.shape[1]
    frames = torch.zeros(b, t, size, size, 3, dtype=torch.uint8)
    explored = torch.zeros(b, t, g, g, dtype=torch.uint8)
    prev = torch.full((b, t), START, dtype=torch.long)
    success = torch.ones(b, t, dtype=torch.bool)
    mask = torch.zeros(b, t, dtype=torch.bool)
    actions = torch.full((b, t), -100, dtype=torch.long)
    use_explored = torch.tensor([mods.explored for _, _, mods in items])
    for k, ((m, _, _), n) in enumerate(zip(items, lengths, strict=True)):
        lang_ids[k, :len(langs[k])] = torch.tensor(langs[k])
        lang_seg[k, :len(segs[k])] = torch.tensor(segs[k])
        s = int(data.start[m])
        frames[k, :n] = torch.from_numpy(data.frame[s:s + n])
        explored[k, :n] = torch.from_numpy(data.explored[s:s + n])
        prev[k, :n] = torch.from_numpy(data.prev_action[s:s + n])
        success[k, :n] = torch.from_numpy(data.last_success[s:s + n])
        actions[k, :n] = torch.from_numpy(data.action[s:s + n])
        mask[k, :n] = True
    return Batch(lang_ids, lang_seg, frames, explored, prev, success, mask, use_explored, actions)


def lr_factor(step: int, total: int) -> float:
    """1 for the first half of the steps, then linear to 0 (the paper's schedule)."""
    half = total / 2
    if step < half:
        return 1.0
    return max(0.0, (total - step) / max(total - half, 1.0))


def sample_modalities(rng: np.random.Generator, s: TrainSettings) -> Modalities:
    u = rng.random()
    language = ('none' if u < s.p_no_language else
                'partial' if u < s.p_no_language + s.p_no_next else 'full')
    return Modalities(language, bool(rng.random() >= s.p_no_explored))


def batches(order: np.ndarray, data: Segments, batch_size: int) -> list[np.ndarray]:
    """Batches of similar lengths: chunks of 20 batches sorted by length, then shuffled."""
    out = []
    chunk = batch_size * 20
    for c in range(0, len(order), chunk):
        part = order[c:c + chunk]
        part = part[np.argsort(data.length[part], kind='stable')]
        out += [part[k:k + batch_size] for k in range(0, len(part), batch_size)]
    return out


@torch.no_grad()
def evaluate(model: ExplorationTransformer, data: Segments, segments: np.ndarray,
             vocab: Vocabulary, mods: Modalities = Modalities(), max_steps: int = 64,
             annotations: str = 'first', batch_size: int = 64) -> dict[str, Any]:
    """Teacher-forced next-action metrics over segments (``annotations``: ``'first'`` or
    ``'all'``): accuracy, per-action recall and precision, Stop recall / precision."""
    model.eval()
    items = [(int(m), a, mods) for m in segments
             for a in (range(data.n_annotations(int(m))) if annotations == 'all' else [0])]
    confusion = np.zeros((len(ACTIONS), len(ACTIONS)), dtype=np.int64)
    for k in range(0, len(items), batch_size):
        batch = collate(data, items[k:k + batch_size], vocab, max_steps)
        logits = model(batch.to(next(model.parameters()).device)).cpu()
        pred = logits.argmax(-1)
        assert batch.actions is not None
        ok = batch.step_mask
        np.add.at(confusion, (batch.actions[ok].numpy(), pred[ok].numpy()), 1)
    total = confusion.sum()
    out: dict[str, Any] = {'accuracy': float(np.trace(confusion) / max(total, 1)),
                           'steps': int(total), 'segments': len(segments),
                           'samples': len(items)}
    for k, name in enumerate(ACTIONS):
        out[f'recall_{name}'] = float(confusion[k, k] / max(confusion[k].sum(), 1))
        out[f'precision_{name}'] = float(confusion[k, k] / max(confusion[:, k].sum(), 1))
    out['confusion'] = confusion.tolist()
    return out


BUDGET_PROBE_BATCHES = 10
"""Every this many optimiser steps the total is re-fitted to the budget at the pace so far."""
EVAL_RESERVE_S = 120.0
"""Seconds kept for the final evaluations within the budget."""


def budgeted_steps(total: int, done: int, elapsed_s: float, budget_s: float) -> int:
    """The optimiser steps that fit ``budget_s`` at the pace of the first ``done`` steps (at
    most ``total``, at least ``done``); the lr schedule is laid over this new total."""
    per_step = elapsed_s / max(done, 1)
    return max(done, min(total, int(budget_s / max(per_step, 1e-9))))


STOP_THRESHOLDS = (0.05, 0.08, 0.1, 0.12, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5)


@torch.no_grad()
def stop_probabilities(model: ExplorationTransformer, data: Segments, segments: np.ndarray,
                       vocab: Vocabulary, max_steps: int) -> list[np.ndarray]:
    """Per segment, p(Stop) at each of its steps (teacher forcing, first annotation)."""
    model.eval()
    out: list[np.ndarray] = []
    for k in range(0, len(segments), 64):
        items = [(int(m), 0, Modalities()) for m in segments[k:k + 64]]
        batch = collate(data, items, vocab, max_steps)
        p = model(batch).softmax(-1)[..., STOP_INDEX]
        out += [p[i, :int(batch.step_mask[i].sum())].numpy() for i in range(len(items))]
    return out


def choose_stop_threshold(model: ExplorationTransformer, data: Segments, segments: np.ndarray,
                          vocab: Vocabulary, max_steps: int) -> tuple[float, dict[str, Any]]:
    """The p(Stop) above which the policy stops, chosen on the selection floor plans: the
    threshold whose first crossing is most often within one step of the expert's Stop (ties:
    the higher threshold). Returns it and the timing figures of every threshold tried."""
    probs = stop_probabilities(model, data, segments, vocab, max_steps)
    timing: dict[str, Any] = {}
    best = (-1.0, 0.5)
    for tau in STOP_THRESHOLDS:
        err = []
        for p in probs:
            hits = np.flatnonzero(p >= tau)
            err.append((int(hits[0]) if len(hits) else len(p) + 10) - (len(p) - 1))
        e = np.array(err)
        within = float(np.mean(np.abs(e) <= 1))
        timing[str(tau)] = {'within_1': within, 'early': float(np.mean(e < -1)),
                            'late_or_never': float(np.mean(e > 1))}
        if within >= best[0]:
            best = (within, tau)
    return best[1], timing


def split_segments(data: Segments, held_out: tuple[str, ...] = SELECTION_FLOOR_PLANS,
                   max_steps: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """(training, selection) segment indices: selection = the held-out floor plans."""
    plans = np.array([data.floor_plan(m) for m in range(len(data.start))])
    sel = np.isin(plans, held_out)
    ok = data.length <= max_steps
    return np.flatnonzero(~sel & ok), np.flatnonzero(sel)


def file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def git_commit() -> str:
    try:
        return subprocess.run(['git', 'rev-parse', 'HEAD'], capture_output=True, text=True,
                              check=False).stdout.strip()
    except OSError:
        return ''


def train(data_root: Path | Sequence[Path], out: Path, settings: TrainSettings,
          model_config: ModelConfig, command: str, limit_shards: int | None = None,
          init: Path | None = None) -> dict[str, Any]:
    """Train, keep the best epoch on the selection floor plans, save it with its sidecar
    (``data_root``: one rendered split folder or several, the first the expert's).

    ``init``: a checkpoint to fine-tune (a DAgger round on the module's own rollouts): its
    weights, vocabulary and model configuration are kept, ``model_config`` is ignored."""
    roots = [data_root] if isinstance(data_root, Path) else list(data_root)
    data_root = roots[0]
    torch.set_num_threads(settings.threads)
    torch.manual_seed(settings.seed)
    rng = np.random.default_rng(settings.seed)
    t_load = time.monotonic()
    data = load_segments(roots, limit_shards)
    train_idx, sel_idx = split_segments(data, max_steps=settings.max_steps)
    init_meta: dict[str, Any] | None = None
    if init is not None:
        model, vocab, init_meta = checkpoint.load(init)
        config = model.config
        if (config.frame_size, config.explored_size) != (int(data.frame.shape[1]),
                                                         int(data.explored.shape[1])):
            raise ValueError(f'{init}: frames {config.frame_size} / explored area '
                             f'{config.explored_size} differ from the data\'s '
                             f'{data.frame.shape[1]} / {data.explored.shape[1]}')
        if config.max_steps < settings.max_steps:
            raise ValueError(f'{init}: max_steps {config.max_steps} < {settings.max_steps}')
        model = model.to(settings.device)
    else:
        vocab = Vocabulary.build([t for m in train_idx
                                  for a in range(data.n_annotations(int(m)))
                                  for t in data.language(int(m), a) if t],
                                 settings.min_count, settings.tokenizer_scheme)
        config = replace(model_config, vocab_size=len(vocab),
                         frame_size=int(data.frame.shape[1]),
                         explored_size=int(data.explored.shape[1]),
                         max_steps=settings.max_steps, max_tokens=MAX_LANGUAGE_TOKENS)
        model = ExplorationTransformer(config).to(settings.device)
    load_s = time.monotonic() - t_load
    opt = torch.optim.Adam(model.parameters(), lr=settings.lr,
                           weight_decay=settings.weight_decay)
    class_weights = torch.ones(len(ACTIONS))
    class_weights[STOP_INDEX] = settings.stop_weight
    loss_fn = nn.CrossEntropyLoss(weight=class_weights.to(settings.device), ignore_index=-100,
                                  label_smoothing=settings.label_smoothing)
    epochs = settings.epochs
    per_epoch = len(batches(train_idx, data, settings.batch_size))
    total = epochs * per_epoch
    history: list[dict[str, Any]] = []
    best: tuple[float, int, dict[str, torch.Tensor]] | None = None
    t0 = time.monotonic()
    step = 0
    epoch = 0
    eval_s = 0.0
    while step < total:
        model.train()
        order = rng.permutation(train_idx)
        n_batches = min(per_epoch, total - step)
        bar = Progress(n_batches, f'epoch {epoch + 1}/{-(-total // per_epoch)}')
        losses = []
        for idx in batches(order, data, settings.batch_size)[:n_batches]:
            rng.shuffle(idx)
            items = [(int(m), int(rng.integers(data.n_annotations(int(m)))),
                      sample_modalities(rng, settings)) for m in idx]
            batch = collate(data, items, vocab, settings.max_steps).to(settings.device)
            for g in opt.param_groups:
                g['lr'] = settings.lr * lr_factor(step, total)
            logits = model(batch)
            assert batch.actions is not None
            loss = loss_fn(logits.reshape(-1, logits.shape[-1]), batch.actions.reshape(-1))
            opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            opt.step()
            step += 1
            losses.append(loss.item())
            bar.update(1, f'loss {np.mean(losses[-50:]):.3f}')
            if step % BUDGET_PROBE_BATCHES == 0 and settings.budget_min > 0:
                evals = (epoch + 1) * eval_s
                total = budgeted_steps(total, step, time.monotonic() - t0 - evals,
                                       settings.budget_min * 60 - load_s - evals
                                       - EVAL_RESERVE_S)
            if step >= total:
                break
        bar.close()
        t_eval = time.monotonic()
        metrics = evaluate(model, data, sel_idx, vocab, max_steps=settings.max_steps)
        eval_s = max(eval_s, time.monotonic() - t_eval)
        elapsed = time.monotonic() - t0
        history.append({'epoch': epoch + 1, 'batches': len(losses),
                        'loss': float(np.mean(losses)),
                        'selection_accuracy': metrics['accuracy'],
                        'selection_stop_recall': metrics['recall_Stop'],
                        'lr_end': settings.lr * lr_factor(step, total),
                        'elapsed_s': round(elapsed, 1)})
        print(json.dumps(history[-1]), file=sys.stderr, flush=True)
        if best is None or metrics['accuracy'] > best[0]:
            best = (metrics['accuracy'], epoch + 1,
                    {k: v.detach().clone() for k, v in model.state_dict().items()})
        epoch += 1
    epochs = epoch
    assert best is not None
    model.load_state_dict(best[2])
    checkpoint.round_trip_float16(model)
    train_s = time.monotonic() - t0
    selection = evaluate(model, data, sel_idx, vocab, max_steps=settings.max_steps)
    threshold, timing = choose_stop_threshold(model, data, sel_idx, vocab, settings.max_steps)
    index_path = data_root / 'index.json'
    sidecar = {
        'command': command,
        'data': {'root': str(data_root), 'index_sha256': file_sha256(index_path),
                 'config': json.loads(index_path.read_text())['config'],
                 'train_segments': len(train_idx), 'selection_segments': len(sel_idx),
                 'train_steps': int(data.length[train_idx].sum()),
                 'selection_floor_plans': list(SELECTION_FLOOR_PLANS),
                 'limit_shards': limit_shards,
                 'also': [{'root': str(r),
                           'index_sha256': file_sha256(r / 'index.json'),
                           'config': json.loads((r / 'index.json').read_text())['config']}
                          for r in roots[1:]]},
        'settings': asdict(settings),
        'init': None if init is None else {'checkpoint': str(init),
                                           'git_commit': (init_meta or {}).get('git_commit'),
                                           'command': (init_meta or {}).get('command')},
        'epochs_run': epochs,
        'optimizer_steps': step,
        'batches_per_epoch': per_epoch,
        'best_epoch': best[1],
        'history': history,
        'metrics': {'selection': {k: v for k, v in selection.items() if k != 'confusion'},
                    'selection_confusion': selection['confusion'],
                    'selection_stop_timing': timing},
        'stop_threshold': threshold,
        'time': {'load_s': round(load_s, 1), 'train_s': round(train_s, 1),
                 'threads': settings.threads, 'device': settings.device},
        'parameters': sum(p.numel() for p in model.parameters()),
        'git_commit': git_commit(),
        'torch': torch.__version__,
        'actions': list(ACTIONS),
        'stop_index': STOP_INDEX,
    }
    weights, side = checkpoint.save(out, model, vocab, sidecar)
    return {'weights': str(weights), 'sidecar': str(side), 'best_epoch': best[1],
            'selection_accuracy': selection['accuracy'], 'train_s': round(train_s, 1)}


def parse_overrides(pairs: list[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``KEY=VALUE`` -> (TrainSettings fields, ModelConfig fields as ``model.KEY``)."""
    settings: dict[str, Any] = {}
    model: dict[str, Any] = {}
    for pair in pairs:
        key, _, value = pair.partition('=')
        target, fields, name = ((model, ModelConfig.__dataclass_fields__, key[6:])
                                if key.startswith('model.')
                                else (settings, TrainSettings.__dataclass_fields__, key))
        if name not in fields:
            raise SystemExit(f'unknown setting {key!r} (known: {", ".join(fields)})')
        try:
            target[name] = json.loads(value)
        except json.JSONDecodeError:
            target[name] = value
        if isinstance(target[name], list):
            target[name] = tuple(target[name])
    return settings, model


def main_train(args: Any) -> int:
    extra, model_extra = parse_overrides(args.set or [])
    settings = TrainSettings(epochs=args.epochs, budget_min=args.budget_min,
                             threads=args.threads, device=args.device, seed=args.seed, **extra)
    command = 'python -m amslam_exploration.learning ' + ' '.join(args.argv)
    roots = [Path(d) for d in (args.data or ['data/exploration/alfred_train'])]
    if args.init and model_extra:
        raise SystemExit('--init keeps the checkpoint\'s model: no --set model.KEY with it')
    result = train(roots, Path(args.out), settings, ModelConfig(**model_extra), command,
                   args.limit_shards, Path(args.init) if args.init else None)
    print(json.dumps(result))
    return 0
