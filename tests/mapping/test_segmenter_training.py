"""The segmenter's training loss: computed at the head's own resolution (stride 2), with the
targets brought there (first pixel of a block for the class, any pixel for a seam), and able to
fit a fixed batch."""

from __future__ import annotations

import pytest
import torch

from amslam_mapping.segmenter.classes import BOUNDARY_BIT, N_CLASSES
from amslam_mapping.segmenter.model import SegmenterConfig, SegmenterNet
from amslam_mapping.segmenter.training import TrainSettings, loss_targets, loss_terms


def test_targets_at_stride_two() -> None:
    targets = torch.zeros((1, 4, 4), dtype=torch.int64)
    targets[0, 0, 0] = 7
    targets[0, 1, 1] = 9                     # not a block's first pixel: not the block's class
    targets[0, 3, 2] = 5 | BOUNDARY_BIT      # a seam pixel anywhere marks its block
    classes, boundary = loss_targets(targets, 2)
    assert classes.tolist() == [[[7, 0], [0, 0]]]
    assert boundary.tolist() == [[[0.0, 0.0], [0.0, 1.0]]]
    same, seam = loss_targets(targets, 1)
    assert torch.equal(same, targets & (BOUNDARY_BIT - 1)) and seam.sum() == 1


def test_the_loss_needs_logits_at_its_stride() -> None:
    net = SegmenterNet(SegmenterConfig(N_CLASSES, (8, 8, 8, 8, 8), 32))
    rgb = torch.rand(2, 3, 32, 32)
    targets = torch.randint(0, N_CLASSES, (2, 32, 32))
    half = net(rgb, full_size=False)
    assert half.shape == (2, N_CLASSES + 1, 16, 16)
    assert net(rgb).shape == (2, N_CLASSES + 1, 32, 32)
    weights = torch.ones(N_CLASSES)
    ce, bce = loss_terms(half, targets, weights, TrainSettings())
    assert ce.item() > 0 and bce.item() > 0
    with pytest.raises(ValueError, match='stride 2'):
        loss_terms(net(rgb), targets, weights, TrainSettings())


def test_a_fixed_batch_is_fitted() -> None:
    torch.manual_seed(0)
    net = SegmenterNet(SegmenterConfig(N_CLASSES, (8, 8, 8, 8, 8), 32))
    rgb = torch.rand(2, 3, 32, 32)
    targets = torch.zeros((2, 32, 32), dtype=torch.int64)
    targets[:, :, 16:] = 12                  # two types, left and right
    opt = torch.optim.Adam(net.parameters(), 1e-2)
    settings, weights = TrainSettings(), torch.ones(N_CLASSES)
    losses = []
    for _ in range(30):
        ce, bce = loss_terms(net(rgb, full_size=False), targets, weights, settings)
        opt.zero_grad()
        (ce + bce).backward()
        opt.step()
        losses.append(float(ce.detach()))
    assert losses[-1] < 0.5 * losses[0]
