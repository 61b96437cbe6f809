"""Fitting a checkpoint's confidence calibration again (``segmenter calibrate``): the network is
kept, the calibration gets one row of weights per group, and a checkpoint of the earlier
single-row calibration is refused with the command that fits it again."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from amslam_mapping.segmenter import cli
from amslam_mapping.segmenter.classes import CLASS_INDEX, N_CLASSES
from amslam_mapping.segmenter.data import Frames
from amslam_mapping.segmenter.inference import Segmenter, save_checkpoint
from amslam_mapping.segmenter.model import SegmenterConfig, SegmenterNet
from amslam_mapping.segmenter.postprocess import FEATURES


def _tiny_net() -> SegmenterNet:
    torch.manual_seed(0)
    return SegmenterNet(SegmenterConfig(N_CLASSES, (8, 8, 8, 8, 8), 128))


def _frames(n: int = 4, size: int = 128) -> Frames:
    """Frames with a wall, a cabinet and a mug per frame (ids 1, 2, 3)."""
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (n, size, size, 3), dtype=np.uint8)
    ids = np.ones((n, size, size), dtype=np.uint16)
    ids[:, 40:90, 10:60] = 2
    ids[:, 60:70, 80:92] = 3
    classes = np.full((n, size, size), CLASS_INDEX['Wall'], dtype=np.uint8)
    classes[ids == 2] = CLASS_INDEX['Cabinet']
    classes[ids == 3] = CLASS_INDEX['Mug']
    return Frames(rgb, classes, ids, ['FloorPlan12'] * n)


def test_an_earlier_calibration_is_refused_with_the_command_that_fits_it_again(
        tmp_path: Path) -> None:
    path = tmp_path / 'old.pt'
    save_checkpoint(path, _tiny_net(), np.array([8.0, -2.0, 0.3, -2.0, 0.0, -6.0]))
    with pytest.raises(ValueError, match='segmenter calibrate --checkpoint'):
        Segmenter.load(path)


def test_calibrate_keeps_the_network_and_writes_a_calibration_per_group(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    net = _tiny_net()
    old = tmp_path / 'old.pt'
    save_checkpoint(old, net, np.zeros(6), {'command': 'train ...'})
    old.with_suffix('.json').write_text(json.dumps({'command': 'train ...', 'seed': 3}))
    asked: list[dict[str, Any]] = []

    def load_frames(dataset: Path, subset: str, **kwargs: Any) -> Frames:
        asked.append({'dataset': dataset, 'subset': subset, **kwargs})
        return _frames()

    monkeypatch.setattr(cli.seg_data, 'load_frames', load_frames)
    new = tmp_path / 'new.pt'
    assert cli.main(['calibrate', '--checkpoint', str(old), '--out', str(new),
                     '--dataset', str(tmp_path / 'data')]) == 0
    assert asked and asked[0]['subset'] == 'validation' and asked[0]['keep_ids']
    seg = Segmenter.load(new)
    assert seg.calibration.shape == (2, len(FEATURES)) and np.isfinite(seg.calibration).all()
    for key, value in net.state_dict().items():
        assert torch.equal(seg.net.state_dict()[key].to(value.dtype), value), key
    sidecar = json.loads(new.with_suffix('.json').read_text())
    assert sidecar['seed'] == 3 and sidecar['command'] == 'train ...'   # kept
    assert sidecar['recalibration']['from'] == str(old)
    assert sidecar['recalibration']['features'] == list(FEATURES)
    assert np.asarray(sidecar['calibration']).shape == (2, len(FEATURES))
    assert sidecar['metrics']['validation (held-out train floor plans)']['frames'] == 4
