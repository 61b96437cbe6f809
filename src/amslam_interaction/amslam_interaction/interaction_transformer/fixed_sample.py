"""The checkpoint's fixed sample: a few held-out subgoals and what the shipped weights say on them.

``train`` writes ``<checkpoint>.sample.npz`` (the padded inputs of the first
:data:`SAMPLE_RECORDS` held-out records with their first instruction) and records in the sidecar
(``fixed_sample``) the predicted actions and types, their accuracy and a checksum of the logits,
so that a test can load the checkpoint without the dataset and check that it still answers the
same.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from amslam_interaction.parsers.tokenizer import Vocabulary

from .data import Batch, Subgoals, make_batch
from .features import END_INDEX
from .model import InteractionTransformer

SAMPLE_RECORDS = 24
TENSORS = ('words', 'frames', 'prev_action', 'prev_type', 'action', 'object_type', 'steps')


def sample_path(weights: Path) -> Path:
    return weights.with_suffix('.sample.npz')


def sample_batch(held_out: Subgoals, vocab: Vocabulary, n: int = SAMPLE_RECORDS) -> Batch:
    """The first ``n`` held-out records, each with its first instruction."""
    return make_batch(held_out, vocab, [(r, 0) for r in range(min(n, len(held_out)))])


def write_sample(path: Path, batch: Batch) -> None:
    np.savez_compressed(path, **{k: getattr(batch, k).numpy() for k in TENSORS})


def read_sample(path: Path) -> Batch:
    with np.load(path) as z:
        arrays = {k: torch.from_numpy(z[k]) for k in TENSORS}
    return Batch(**arrays, record=list(range(int(arrays['words'].shape[0]))))


@torch.inference_mode()
def answers(model: InteractionTransformer, batch: Batch) -> dict[str, Any]:
    """Predicted actions and types (padding dropped), their accuracy and the logits' sums
    (in eval mode: no dropout)."""
    model.eval()
    actions, types = model(batch.words, batch.frames, batch.prev_action, batch.prev_type,
                           batch.steps)
    steps = batch.steps
    acting = steps & (batch.action != END_INDEX)
    pred_a, pred_t = actions.argmax(-1), types.argmax(-1)
    return {'records': int(steps.shape[0]), 'steps': int(steps.sum()),
            'predicted_actions': pred_a[steps].tolist(),
            'predicted_types': pred_t[acting].tolist(),
            'action_accuracy': round(float((pred_a[steps] == batch.action[steps]).float()
                                           .mean()), 4),
            'type_accuracy': round(float((pred_t[acting] == batch.object_type[acting]).float()
                                         .mean()), 4),
            'action_logits_sum': round(float(actions[steps].sum()), 3),
            'type_logits_abs_sum': round(float(types[acting].abs().sum()), 3)}
