"""Aggregation: spatial transformer == integer placement == a brute-force reference."""

import math

import numpy as np
import pytest
import torch

from amslam_mapping.neural_slam import SemanticMap
from amslam_mapping.spatial_transformer import (
    aggregate_integer,
    aggregate_stn,
    egocentric_integer,
    egocentric_stn,
)

G = 37


def reference_cell(pose, i, j, depth, width, anchor=None):
    """Map cell of egocentric cell (i, j), by rotating a math-frame vector with trig."""
    row, col, rot = pose
    ai, aj = (depth - 1, width // 2) if anchor is None else anchor
    ahead, lateral = ai - i, j - aj
    # Math frame: x = column (right), y = up (= -row). Agent facing up: ahead -> +y, right -> +x.
    th = math.radians(rot)  # clockwise rotation
    x = lateral * math.cos(th) + ahead * math.sin(th)
    y = -lateral * math.sin(th) + ahead * math.cos(th)
    return row - round(y), col + round(x)


def reference_aggregate(patches, poses, size=G, anchor=None):
    c, depth, width = patches[0].shape
    grid = np.zeros((c, size, size), dtype=np.float64)
    for patch, pose in zip(patches, poses, strict=True):
        for i in range(depth):
            for j in range(width):
                r, cc = reference_cell(pose, i, j, depth, width, anchor)
                if 0 <= r < size and 0 <= cc < size:
                    for k in range(c):
                        grid[k, r, cc] = max(grid[k, r, cc], patch[k, i, j])
    return grid


def random_poses(rng, n):
    # Includes poses near and beyond the border so that patches are clipped.
    return [(int(rng.integers(-4, G + 4)), int(rng.integers(-4, G + 4)),
             int(rng.choice([0, 90, 180, 270]))) for _ in range(n)]


@pytest.mark.parametrize('shape', [(3, 10, 7), (1, 5, 3), (2, 4, 4), (2, 1, 1)])
def test_integer_and_stn_equal_reference(shape):
    rng = np.random.default_rng(sum(shape))
    poses = random_poses(rng, 25)
    patches = [rng.random(shape) for _ in poses]
    ref = reference_aggregate(patches, poses)
    integer = np.zeros_like(ref)
    for p, pose in zip(patches, poses, strict=True):
        aggregate_integer(integer, p, pose)
    stn = aggregate_stn(torch.zeros(ref.shape, dtype=torch.float64),
                        torch.from_numpy(np.stack(patches)), poses).numpy()
    np.testing.assert_array_equal(integer, ref)
    np.testing.assert_array_equal(stn, ref)
    assert ref.max() > 0  # the test exercises real placements


def test_stn_float32_and_bilinear_agree():
    rng = np.random.default_rng(7)
    poses = random_poses(rng, 20)
    patches = rng.random((20, 21, 10, 7)).astype(np.float32)
    ref = reference_aggregate(list(patches), poses).astype(np.float32)
    g = torch.zeros((21, G, G))
    nearest = aggregate_stn(g, torch.from_numpy(patches), poses).numpy()
    bilinear = aggregate_stn(g, torch.from_numpy(patches), poses, mode='bilinear').numpy()
    np.testing.assert_array_equal(nearest, ref)
    np.testing.assert_allclose(bilinear, ref, atol=1e-5)


def test_semantic_map_backends_equal_reference():
    rng = np.random.default_rng(3)
    poses = random_poses(rng, 30)
    patches = [rng.random((21, 10, 7)).astype(np.float32) for _ in poses]
    a, b = SemanticMap(backend='integer'), SemanticMap(backend='stn')
    for p, pose in zip(patches, poses, strict=True):
        a.update(pose, p)
        b.update(pose, p)
    ref = reference_aggregate(patches, poses).astype(np.float32)
    np.testing.assert_array_equal(a.confidences, ref)
    np.testing.assert_array_equal(b.confidences, ref)


def test_known_placement_facing_each_way():
    # One hot cell 2 ahead and 1 right of the agent at (18, 18).
    patch = np.zeros((1, 10, 7))
    patch[0, 7, 4] = 1.0
    expected = {0: (16, 19), 90: (19, 20), 180: (20, 17), 270: (17, 16)}
    for rot, cell in expected.items():
        g = np.zeros((1, G, G))
        aggregate_integer(g, patch, (18, 18, rot))
        assert list(zip(*np.nonzero(g[0]), strict=True)) == [cell]


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_egocentric_view_equals_reference_and_inverts_placement(seed):
    rng = np.random.default_rng(seed)
    grid = rng.random((2, G, G))
    for pose in random_poses(rng, 10):
        integer = egocentric_integer(grid, pose, G, G, (18, 18))
        stn = egocentric_stn(torch.from_numpy(grid), pose, (G, G), (18, 18)).numpy()
        ref = np.zeros_like(integer)
        for i in range(G):
            for j in range(G):
                r, c = reference_cell(pose, i, j, G, G, (18, 18))
                if 0 <= r < G and 0 <= c < G:
                    ref[:, i, j] = grid[:, r, c]
        np.testing.assert_array_equal(integer, ref)
        np.testing.assert_array_equal(stn, ref)
    # Viewing a placed patch at the same pose gives the patch back.
    patch = rng.random((2, 10, 7)) + 0.1
    g = np.zeros((2, G, G))
    aggregate_integer(g, patch, (18, 18, 90))
    np.testing.assert_array_equal(egocentric_integer(g, (18, 18, 90), 10, 7), patch)
