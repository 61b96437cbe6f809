"""The shipped multimodal exploration checkpoint: it loads, its sidecar says how it was made, and
it answers its fixed sample (held-out segments shipped beside it) as recorded."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from amslam_exploration.learning.fixed_sample import answers, batch_from_arrays, sample_path
from amslam_exploration.multimodal import checkpoint

MAX_BYTES = 20 * 1024 * 1024


@pytest.fixture(scope='module')
def shipped():  # type: ignore[no-untyped-def]
    weights, _ = checkpoint.paths(None)
    if not weights.exists():
        pytest.skip(f'no shipped checkpoint at {weights}')
    return (*checkpoint.load(None), weights)


def test_sidecar_says_how_it_was_made(shipped) -> None:  # type: ignore[no-untyped-def]
    model, vocab, meta, weights = shipped
    assert weights.stat().st_size <= MAX_BYTES
    for key in ('command', 'data', 'settings', 'metrics', 'time', 'history', 'best_epoch',
                'git_commit', 'torch', 'parameters'):
        assert key in meta, key
    assert meta['settings']['seed'] == 0 and meta['data']['index_sha256']
    assert meta['time']['train_s'] <= 45 * 60 + 60
    assert meta['parameters'] == sum(p.numel() for p in model.parameters())
    assert len(vocab) == model.config.vocab_size
    # the shipped run (25 epochs, 4520 steps): 0.799 next-action accuracy, Stop recall 0.46
    assert 0.78 <= meta['metrics']['selection']['accuracy'] <= 1.0
    assert meta['metrics']['selection']['recall_Stop'] >= 0.3
    assert 0.0 < meta['stop_threshold'] < 1.0   # chosen on the selection floor plans


def test_fixed_sample_answers_as_recorded(shipped) -> None:  # type: ignore[no-untyped-def]
    model, _, meta, weights = shipped
    recorded = meta['fixed_sample']
    with np.load(sample_path(weights)) as z:
        batch = batch_from_arrays({k: z[k] for k in z.files})
    torch.set_num_threads(1)
    got = answers(model, batch)
    assert got['steps'] == recorded['steps']
    assert np.mean(np.array(got['predicted']) == np.array(recorded['predicted'])) >= 0.95
    assert got['logits_sum'] == pytest.approx(recorded['logits_sum'], rel=1e-3, abs=1e-2)
    assert got['accuracy'] == pytest.approx(recorded['accuracy'], abs=0.05)
    assert got['accuracy'] >= 0.5  # well above chance (4 actions; MoveAhead alone is ~0.5)
