"""`train --init`: a DAgger round fine-tunes a checkpoint, keeping its vocabulary and model.

On a tiny synthetic rendered split (two trajectories, one on a selection floor plan), one
epoch from the shipped checkpoint: the saved model has the shipped vocabulary and config, its
weights moved, and the sidecar names the checkpoint it started from. Data of another frame size
is refused with a clear error.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from amslam_exploration.learning.segments import SELECTION_FLOOR_PLANS
from amslam_exploration.learning.training import ModelConfig, TrainSettings, train
from amslam_exploration.multimodal import checkpoint
from amslam_exploration.multimodal.features import START, STOP_INDEX


def _write_split(root: Path, size: int, seed: int = 0) -> Path:
    rng = np.random.default_rng(seed)
    lengths = [5, 4, 6, 3]
    trajectory = [0, 0, 1, 1]
    n = sum(lengths)
    action = rng.integers(0, STOP_INDEX, n).astype(np.int8)
    ends = np.cumsum(lengths) - 1
    action[ends] = STOP_INDEX
    prev = np.roll(action, 1)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    prev[starts] = START
    ann = {'goal': 'put a mug in the sink',
           'instructions': ['walk to the counter', 'pick up the mug', 'turn to the sink',
                            'put the mug in the sink']}
    metas = [{'task_id': 't0', 'floor_plan': 'FloorPlan1', 'task_type': 'x', 'annotations': [ann]},
             {'task_id': 't1', 'floor_plan': SELECTION_FLOOR_PLANS[0], 'task_type': 'x',
              'annotations': [ann]}]
    root.mkdir(parents=True)
    np.savez(root / 'shard_000.npz',
             frame=rng.integers(0, 255, (n, size, size, 3), dtype=np.uint8),
             explored=rng.integers(0, 2, (n, 37, 37), dtype=np.uint8),
             action=action, prev_action=prev, last_success=np.ones(n, dtype=bool),
             seg_trajectory=np.array(trajectory, dtype=np.int32),
             seg_subgoal=np.array([0, 2, 0, 2], dtype=np.int16),
             seg_start=starts.astype(np.int32), seg_length=np.array(lengths, dtype=np.int16),
             seg_target_visible=np.ones(4, dtype=bool),
             trajectories=np.array(json.dumps(metas)))
    (root / 'index.json').write_text(json.dumps({'shards': ['shard_000.npz'],
                                                 'config': {'split': 'synthetic'}}))
    return root


@pytest.mark.slow
def test_init_fine_tunes_the_checkpoint_and_keeps_its_vocabulary(tmp_path: Path) -> None:
    shipped, vocab, _ = checkpoint.load()
    data = _write_split(tmp_path / 'data', shipped.config.frame_size)
    settings = TrainSettings(epochs=1, batch_size=2, budget_min=0, lr=1e-2)
    result = train(data, tmp_path / 'out', settings, ModelConfig(), 'test',
                   init=checkpoint.paths(None)[0])
    tuned, tuned_vocab, tuned_meta = checkpoint.load(result['weights'])
    assert tuned_vocab.tokens == vocab.tokens
    assert tuned.config == shipped.config
    assert tuned_meta['init']['checkpoint'].endswith('.pt')
    moved = sum(float((a - b).abs().sum()) for a, b in
                zip(tuned.state_dict().values(), shipped.state_dict().values(), strict=True)
                if a.is_floating_point())
    assert moved > 0


def test_init_refuses_data_of_another_frame_size(tmp_path: Path) -> None:
    shipped, _, _ = checkpoint.load()
    data = _write_split(tmp_path / 'data', shipped.config.frame_size // 2)
    with pytest.raises(ValueError, match='frames'):
        train(data, tmp_path / 'out', TrainSettings(epochs=1, budget_min=0), ModelConfig(),
              'test', init=checkpoint.paths(None)[0])
    assert not (tmp_path / 'out').exists()
