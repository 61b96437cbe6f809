"""The Neural SLAM local-map CNN: shapes, the registered part, and the shipped checkpoint's
metrics on a fixed alfred_dev_unseen sample (docs/neural_slam.md)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import torch

from amslam_mapping.local_predictor import LOCAL_PREDICTORS
from amslam_mapping.mapping_node import MappingParameters
from amslam_mapping.neural_predictor import checkpoint
from amslam_mapping.neural_predictor.frames import resize_rgb
from amslam_mapping.neural_predictor.model import LocalMapNet, ModelConfig, cell_pixels
from amslam_mapping.neural_predictor.predictor import NeuralLocalPredictor
from amslam_mapping.neural_predictor.training import TrainSettings, learning_rate, make_batch
from amslam_mapping.observations import CameraFrame
from amslam_sim.alfred import data as alfred_data

SHIPPED = pytest.mark.skipif(not checkpoint.DEFAULT_CHECKPOINT.is_file(),
                             reason='no shipped checkpoint (train it first)')


@pytest.mark.parametrize('ipm_levels', [(1, 2), ()])
def test_model_shapes_and_absent_slots(ipm_levels: tuple[int, ...]) -> None:
    torch.manual_seed(0)
    model = LocalMapNet(ModelConfig(ipm_levels=ipm_levels)).eval()
    images = torch.rand(2, 3, 3, 64, 64)
    present = torch.tensor([[1.0, 1.0, 0.0], [1.0, 1.0, 1.0]])
    logits = model(images, present)
    assert logits.shape == (2, 21, 10, 7) and torch.isfinite(logits).all()
    # an absent slot's image does not matter
    other = images.clone()
    other[0, 2] = torch.rand(3, 64, 64)
    assert torch.allclose(model(other, present)[0], logits[0], atol=1e-5)
    assert not torch.allclose(model(other, present.new_ones(2, 3))[0], logits[0], atol=1e-5)


def test_cell_pixels_follow_the_camera() -> None:
    grid, visible = cell_pixels(ModelConfig())
    assert grid.shape == (3, 20, 7, 2) and visible.shape == (3, 20, 7)
    floor = visible[:, :10]
    assert not floor[:, 9].any()                        # the agent's own cell: below the view
    assert floor[2].sum() > floor[1].sum() > floor[0].sum()   # looking further down sees nearer
    # the centre column projects to the image's centre column, mirrored columns mirror
    assert np.allclose(grid[..., 3, 0][visible[..., 3] > 0], 0.0, atol=1e-6)
    both = (visible[..., 0] > 0) & (visible[..., 6] > 0)
    assert both.any() and np.allclose(grid[..., 0, 0][both], -grid[..., 6, 0][both])


def test_mirror_augmentation_flips_frames_and_patch_together() -> None:
    from amslam_mapping.neural_predictor.data import GroupSet

    rng = np.random.default_rng(0)
    g = GroupSet(rng.integers(0, 255, (4, 3, 3, 8, 8), dtype=np.uint8), np.ones((4, 3), bool),
                 rng.integers(0, 2, (4, 21, 10, 7), dtype=np.uint8), rng.random((4, 10, 7)) > .5,
                 np.zeros(4, np.int32), np.zeros(4, np.uint8), ['FloorPlan1'])
    rows = np.arange(4)
    settings = TrainSettings(drop_frame=0.0)
    x0, _, t0, w0 = make_batch(g, rows, None, settings)
    x1, _, t1, w1 = make_batch(g, rows, np.random.default_rng(3), settings)
    for b in range(4):
        same = torch.equal(x1[b], x0[b]) and torch.equal(t1[b], t0[b])
        flipped = (torch.equal(x1[b], x0[b].flip(-1)) and torch.equal(t1[b], t0[b].flip(-1))
                   and torch.equal(w1[b], w0[b].flip(-1)))
        assert same or flipped


def test_learning_rate_decays_over_the_second_half() -> None:
    assert learning_rate(0.0, 5e-3, 0.5) == learning_rate(0.49, 5e-3, 0.5) == 5e-3
    assert learning_rate(0.75, 5e-3, 0.5) == pytest.approx(2.5e-3)
    assert learning_rate(1.0, 5e-3, 0.5) == 0.0


def test_resize_is_area_averaging() -> None:
    rgb = np.arange(4 * 4 * 3, dtype=np.uint8).reshape(1, 4, 4, 3)
    out = resize_rgb(rgb, 2)
    assert out.shape == (1, 3, 2, 2)
    assert out[0, 0, 0, 0] == round(rgb[0, :2, :2, 0].mean())


def test_the_registry_entry_is_lazy() -> None:
    code = ('import sys, amslam_mapping.local_predictor as lp; '
            "assert 'neural' in lp.LOCAL_PREDICTORS.names(); "
            "assert 'amslam_mapping.neural_predictor' not in sys.modules")
    subprocess.run([sys.executable, '-c', code], check=True)


@SHIPPED
def test_registered_part_builds_and_reads_rgb_only() -> None:
    params = MappingParameters(local_predictor='neural')
    predictor = LOCAL_PREDICTORS.create('neural', params)
    assert isinstance(predictor, NeuralLocalPredictor) and not predictor.needs_ground_truth
    rng = np.random.default_rng(1)
    frames = [CameraFrame(h, rng.integers(0, 256, (300, 300, 3), dtype=np.uint8))
              for h in (45, 30, 15)]          # any order; depth and ids None
    patch = predictor.predict(frames)
    assert patch.shape == (21, 10, 7) and patch.dtype == np.float32
    assert (patch >= 0).all() and (patch <= 1).all()
    assert predictor.predict(frames[:1]).shape == (21, 10, 7)
    # a pose seen only at horizons the network was not trained on adds nothing to the map
    assert not predictor.predict([CameraFrame(60, frames[0].rgb)]).any()
    # an explicit checkpoint path
    explicit = MappingParameters(local_predictor='neural',
                                 local_predictor_checkpoint=str(checkpoint.DEFAULT_CHECKPOINT))
    assert np.allclose(LOCAL_PREDICTORS.create('neural', explicit).predict(frames), patch)
    with pytest.raises(FileNotFoundError):
        LOCAL_PREDICTORS.create('neural', MappingParameters(
            local_predictor='neural', local_predictor_checkpoint='/nonexistent.pt'))


@SHIPPED
def test_shipped_checkpoint_size_and_sidecar() -> None:
    assert checkpoint.DEFAULT_CHECKPOINT.stat().st_size <= 20 * 2**20
    side = checkpoint.read_sidecar()
    for key in ('command', 'data', 'seed', 'validation_metrics', 'time', 'fixed_sample'):
        assert key in side
    assert not set(side['data']['validation_floor_plans']) & {'FloorPlan7', 'FloorPlan201',
                                                             'FloorPlan309', 'FloorPlan408'}


@SHIPPED
@pytest.mark.data
@pytest.mark.skipif(not alfred_data.has_data(),
                    reason='no ALFRED data directory (set AMSLAM_ALFRED_DATA)')
def test_shipped_checkpoint_on_the_fixed_dev_sample() -> None:
    from amslam_learning.local_map.evaluation import fixed_sample, fixed_sample_metrics

    sample = fixed_sample()
    assert len(sample.frames) >= 20 and all(len(f) == 3 for f in sample.frames)
    got = fixed_sample_metrics(NeuralLocalPredictor.from_checkpoint(), sample)
    cited = checkpoint.read_sidecar()['fixed_sample']
    for cells in ('all_cells', 'seen_cells'):
        for key in ('navigable_accuracy', 'navigable_iou', 'mean_iou_large'):
            assert got[cells][key] == pytest.approx(cited[cells][key], abs=0.01), (cells, key)
    assert got['all_cells']['navigable_accuracy'] >= FLOORS['navigable_accuracy']
    assert got['all_cells']['navigable_iou'] >= FLOORS['navigable_iou']
    assert got['all_cells']['mean_iou_large'] >= FLOORS['mean_iou_large']
    assert json.dumps(got)  # plain JSON values


FLOORS = {'navigable_accuracy': 0.88, 'navigable_iou': 0.83, 'mean_iou_large': 0.22}
"""What the shipped checkpoint must reach on the fixed sample (set from its measured figures,
with a margin): the checkpoint of the seventh session of 2026-12-22 (two threads, 22.5 epochs
kept) measured navigable accuracy 0.913, navigable IoU 0.850 and mean IoU over the large types
0.267 there; the one before it (6 epochs, one thread) 0.894, 0.819 and 0.181, which the last
two floors fail."""
