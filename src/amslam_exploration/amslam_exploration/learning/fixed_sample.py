"""The checkpoint's fixed sample: a few held-out segments and what the shipped weights say on them.

    python -m amslam_exploration.learning sample [--checkpoint PT] [--data DIR]

Writes ``<checkpoint>.sample.npz`` (the inputs of the first ``n`` segments of the selection floor
plans, with the first annotation's language) and records in the sidecar (``fixed_sample``) the
predicted actions, their accuracy and a checksum of the logits, so that a test can load the
checkpoint without the dataset and check that it still answers the same.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

from amslam_exploration.multimodal import checkpoint
from amslam_exploration.multimodal.model import Batch, ExplorationTransformer

from .training import Modalities, collate, load_segments, split_segments

SAMPLE_SEGMENTS = 4


def sample_path(weights: Path) -> Path:
    return weights.with_suffix('.sample.npz')


def batch_arrays(batch: Batch) -> dict[str, np.ndarray]:
    return {k: v.numpy() for k, v in batch.__dict__.items() if isinstance(v, torch.Tensor)}


def batch_from_arrays(arrays: dict[str, np.ndarray]) -> Batch:
    return Batch(**{k: torch.from_numpy(np.asarray(v)) for k, v in arrays.items()})


@torch.no_grad()
def answers(model: ExplorationTransformer, batch: Batch) -> dict[str, Any]:
    """Predicted actions (padding dropped), accuracy and the logits' checksum."""
    logits = model(batch)
    mask = batch.step_mask
    assert batch.actions is not None
    pred = logits.argmax(-1)
    return {'predicted': pred[mask].tolist(),
            'accuracy': float((pred[mask] == batch.actions[mask]).float().mean()),
            'logits_sum': float(logits[mask].sum()), 'logits_abs_sum': float(
                logits[mask].abs().sum()), 'steps': int(mask.sum())}


def write(weights: Path, data_root: Path, n: int = SAMPLE_SEGMENTS) -> dict[str, Any]:
    model, vocab, meta = checkpoint.load(weights)
    data = load_segments(data_root)
    _, sel = split_segments(data, max_steps=meta['settings']['max_steps'])
    items = [(int(m), 0, Modalities()) for m in sel[:n]]
    batch = collate(data, items, vocab, meta['settings']['max_steps'])
    arrays: dict[str, Any] = batch_arrays(batch)
    np.savez_compressed(sample_path(weights), **arrays)
    out = answers(model, batch)
    meta['fixed_sample'] = {'file': sample_path(weights).name, 'segments': n, **out}
    side = weights.with_suffix('.json')
    side.write_text(json.dumps(meta, indent=1) + '\n')
    return meta['fixed_sample']


def main_sample(args: Any) -> int:
    weights, _ = checkpoint.paths(args.checkpoint)
    print(json.dumps(write(weights, Path(args.data), args.segments)))
    return 0
