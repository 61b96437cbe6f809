"""The recorded subgoals as the learner reads them: one array of steps, records over it, and
batches of (record, instruction) examples."""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from amslam_common.progress import NullStream, Progress
from amslam_interaction.parsers.tokenizer import Vocabulary

from .features import END_INDEX, NO_TYPE, START, encode_language
from .shards import load_shard, shard_paths


@dataclass
class Subgoals:
    """Steps ``frame`` uint8 [N, S, S, 3], ``action`` int [N], ``object_type`` int [N]; records
    ``start`` / ``length`` int [R] and ``meta`` (one dict per record: type, instructions,
    floor plan, ...)."""

    frame: np.ndarray
    action: np.ndarray
    object_type: np.ndarray
    start: np.ndarray
    length: np.ndarray
    meta: list[dict[str, Any]]

    def __len__(self) -> int:
        return len(self.meta)

    def subset(self, keep: Sequence[int]) -> Subgoals:
        """The records ``keep`` (their steps copied into a new array)."""
        steps = [np.arange(self.start[r], self.start[r] + self.length[r]) for r in keep]
        index = np.concatenate(steps) if steps else np.zeros(0, dtype=np.int64)
        lengths = self.length[list(keep)].astype(np.int64)
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]) if len(keep) else lengths
        return Subgoals(self.frame[index], self.action[index], self.object_type[index],
                        starts.astype(np.int64), lengths, [self.meta[r] for r in keep])

    def split_by_floor_plan(self, held_out: Collection[str]) -> tuple[Subgoals, Subgoals]:
        """(records of other floor plans, records of ``held_out`` floor plans)."""
        inside = [r for r, m in enumerate(self.meta) if m['floor_plan'] in held_out]
        chosen = set(inside)
        return (self.subset([r for r in range(len(self)) if r not in chosen]),
                self.subset(inside))

    def examples(self) -> list[tuple[int, int]]:
        """Every (record, instruction) pair."""
        return [(r, a) for r, m in enumerate(self.meta) for a in range(len(m['instructions']))]


def load_subgoals(root: Path, limit: int | None = None, quiet: bool = False) -> Subgoals:
    """Every record of a recorded split folder (``limit``: the first shards only)."""
    paths = shard_paths(root)[:limit]
    parts = []
    bar = Progress(len(paths), f'load {root}', stream=NullStream() if quiet else None)
    for path in paths:
        parts.append(load_shard(path))
        bar.update(1)
    bar.close()
    offsets = np.cumsum([0] + [len(p.arrays['action']) for p in parts])
    meta = [{**m} for p in parts for m in p.records if m['instructions']]
    keep = [len(m['instructions']) > 0 for p in parts for m in p.records]
    start = np.concatenate([p.arrays['rec_start'] + o for p, o in zip(parts, offsets, strict=False)]
                           ) if parts else np.zeros(0, np.int64)
    length = np.concatenate([p.arrays['rec_length'] for p in parts]) if parts else start
    return Subgoals(
        np.concatenate([p.arrays['frame'] for p in parts]) if parts
        else np.zeros((0, 64, 64, 3), np.uint8),
        np.concatenate([p.arrays['action'] for p in parts]).astype(np.int64) if parts else start,
        np.concatenate([p.arrays['object_type'] for p in parts]).astype(np.int64) if parts
        else start,
        start[keep].astype(np.int64), length[keep].astype(np.int64), meta)


@dataclass
class Batch:
    """Padded tensors of a batch of examples (see :meth:`InteractionTransformer.encode`):
    ``words`` [B, L], ``frames`` [B, T, S, S, 3], ``prev_action`` / ``prev_type`` /
    ``action`` / ``object_type`` [B, T], ``steps`` [B, T] (real steps); ``record`` [B]."""

    words: torch.Tensor
    frames: torch.Tensor
    prev_action: torch.Tensor
    prev_type: torch.Tensor
    action: torch.Tensor
    object_type: torch.Tensor
    steps: torch.Tensor
    record: list[int]

    def to(self, device: torch.device) -> Batch:
        return Batch(self.words.to(device), self.frames.to(device), self.prev_action.to(device),
                     self.prev_type.to(device), self.action.to(device),
                     self.object_type.to(device), self.steps.to(device), self.record)


def previous(actions: Sequence[int], types: Sequence[int]) -> tuple[list[int], list[int]]:
    """The past-action inputs of a step sequence: (START, a_0, ..., a_{T-2}) and their types."""
    return [START, *actions[:-1]], [NO_TYPE, *types[:-1]]


def make_batch(data: Subgoals, vocab: Vocabulary, examples: Sequence[tuple[int, int]],
               frames: np.ndarray | None = None) -> Batch:
    """Pad ``examples`` (record, instruction index) into a :class:`Batch`; ``frames``: the
    step frames to use instead of ``data.frame`` (augmented copies, same indexing)."""
    pixels = data.frame if frames is None else frames
    words = [encode_language(vocab, data.meta[r]['instructions'][a]) for r, a in examples]
    n_steps = max(int(data.length[r]) for r, _ in examples)
    n_words = max(len(w) for w in words)
    b = len(examples)
    size = pixels.shape[1]
    out_words = np.zeros((b, n_words), np.int64)
    out_frames = np.zeros((b, n_steps, size, size, 3), np.uint8)
    prev_a = np.full((b, n_steps), START, np.int64)
    prev_t = np.full((b, n_steps), NO_TYPE, np.int64)
    act = np.full((b, n_steps), END_INDEX, np.int64)
    typ = np.full((b, n_steps), NO_TYPE, np.int64)
    steps = np.zeros((b, n_steps), bool)
    for k, (r, _a) in enumerate(examples):
        s, n = int(data.start[r]), int(data.length[r])
        out_words[k, :len(words[k])] = words[k]
        out_frames[k, :n] = pixels[s:s + n]
        actions, types = data.action[s:s + n].tolist(), data.object_type[s:s + n].tolist()
        pa, pt = previous(actions, types)
        prev_a[k, :n], prev_t[k, :n] = pa, pt
        act[k, :n], typ[k, :n] = actions, types
        steps[k, :n] = True
    return Batch(torch.from_numpy(out_words), torch.from_numpy(out_frames),
                 torch.from_numpy(prev_a), torch.from_numpy(prev_t), torch.from_numpy(act),
                 torch.from_numpy(typ), torch.from_numpy(steps), [r for r, _ in examples])
