"""The shipped object interaction transformer: it loads, its sidecar says how it was made, and it
answers its fixed sample (held-out train floor plans' subgoals shipped beside it) as recorded."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from amslam_interaction.interaction_transformer import checkpoint
from amslam_interaction.interaction_transformer.fixed_sample import (
    answers,
    read_sample,
    sample_path,
)
from amslam_interaction.interaction_transformer.policy import load_policy
from amslam_interaction.interaction_transformer.training import HELD_OUT_FLOOR_PLANS

MAX_BYTES = 20 * 1024 * 1024


@pytest.fixture(scope='module')
def shipped():
    weights, _ = checkpoint.paths(None)
    if not weights.exists():
        pytest.skip(f'no shipped checkpoint at {weights}')
    torch.set_num_threads(1)
    return (*checkpoint.load(None), weights)


def test_sidecar_says_how_it_was_made(shipped) -> None:
    model, vocab, meta, weights = shipped
    assert weights.stat().st_size <= MAX_BYTES
    assert sample_path(weights).stat().st_size <= MAX_BYTES
    for key in ('command', 'data', 'seed', 'settings', 'metrics', 'time', 'history', 'best',
                'git_commit', 'torch', 'parameters', 'fixed_sample', 'config', 'vocab'):
        assert key in meta, key
    assert meta['seed'] == meta['settings']['seed'] == 0
    assert meta['data']['index_sha256'] and meta['data']['config']['split'] == 'alfred_train'
    assert meta['data']['held_out_floor_plans'] == sorted(HELD_OUT_FLOOR_PLANS)
    assert meta['data']['held_out_records'] > 0 and meta['data']['train_records'] > 0
    assert meta['time']['train_s'] <= meta['settings']['max_minutes'] * 60 + 300
    assert meta['parameters'] == sum(p.numel() for p in model.parameters())
    assert len(vocab) == model.config.vocab_size
    selection = meta['metrics']['selection']
    assert selection == meta['best'] and 0.0 < selection['action'] <= 1.0
    assert 'alfred_dev_unseen' not in meta['data']['path']


def test_fixed_sample_answers_as_recorded(shipped) -> None:
    model, _, meta, weights = shipped
    recorded = meta['fixed_sample']
    batch = read_sample(sample_path(weights))
    got = answers(model, batch)
    assert got['records'] == recorded['records'] and got['steps'] == recorded['steps']
    for key in ('predicted_actions', 'predicted_types'):
        same = np.array(got[key]) == np.array(recorded[key])
        assert same.mean() >= 0.95, key
    assert got['action_logits_sum'] == pytest.approx(recorded['action_logits_sum'], rel=1e-3,
                                                     abs=0.05)
    assert got['type_logits_abs_sum'] == pytest.approx(recorded['type_logits_abs_sum'],
                                                       rel=1e-3, abs=0.05)
    assert got['action_accuracy'] == pytest.approx(recorded['action_accuracy'], abs=0.03)
    assert got['action_accuracy'] >= 0.5  # well above chance (8 classes)


def test_the_shipped_policy_loads() -> None:
    weights, _ = checkpoint.paths(None)
    if not weights.exists():
        pytest.skip(f'no shipped checkpoint at {weights}')
    policy = load_policy('', lambda: np.zeros((300, 300, 3), np.uint8))
    assert policy.size == policy.model.config.frame_size
