"""The perception dataset: egocentric ground-truth patches, pose groups, shards, resuming."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from amslam_sim.render import gt_semantic_map as gt
from amslam_sim.scenes import procedural
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.tools import perception_dataset as dataset
from amslam_sim.tools.dataset_recorder import EXPERT, HORIZONS, SAMPLED, record, seen_cells
from amslam_sim.world.scene import Pose
from tests.support.alfred import NEEDS_ALFRED


def test_local_patch_is_the_semantic_map_around_the_agent() -> None:
    sim = Simulator(SimConfig(width=32, height=32))
    procedural.start(sim, 'train', 28)
    grid, origin = sim.navigable_grid()
    raster = gt.semantic_raster(sim.scene, grid)
    for a, b in np.argwhere(grid)[::9]:
        i, j = int(a + origin[0]), int(b + origin[1])
        for r in (0, 90, 180, 270):
            crop = gt.semantic_map(sim.scene, Pose(i, j, r), size=19)[:, :10, 6:13]
            assert np.array_equal(gt.local_patch(raster, origin, i, j, r), crop)
            assert gt.local_patch(raster, origin, i, j, r)[-1, 9, 3]   # the agent's own cell


def test_seen_cells_follow_the_patch_layout() -> None:
    points = np.array([[1.0, 2.0 + 0.25 * 9, 0.0],   # nine cells ahead of (4, 8) facing north
                       [1.0 - 0.25 * 3, 2.0, 0.0],   # three to the left
                       [5.0, 5.0, 0.0]])             # outside the patch
    seen = seen_cells(points, 4, 8, 0)
    assert seen.sum() == 2 and seen[0, 3] and seen[9, 0]
    east = seen_cells(np.array([[1.0 + 0.25, 2.0, 1.0]]), 4, 8, 90)
    assert east[8, 3] and east.sum() == 1


def test_record_gives_zigzag_groups_with_patches() -> None:
    sim = Simulator(SimConfig(width=48, height=48, max_steps=10**6))
    procedural.start(sim, 'train', 3)
    actions = [('RotateRight', ''), ('MoveAhead', ''), ('LookDown', ''), ('RotateLeft', '')]
    rec = record(sim, actions, 3, ('test', 3, 0))
    n = len(rec.pose)
    assert rec.source.count(SAMPLED) == 3 and rec.source.count(EXPERT) == n - 3
    assert len(rec.rgb) == 3 * n and rec.frame_horizon == list(HORIZONS) * n
    assert all(p.shape == (21, 10, 7) for p in rec.patch) and all(p[-1, 9, 3] for p in rec.patch)
    assert all(s[:9].any() for s in rec.seen)                  # the views reach ahead
    assert set(np.unique(np.stack(rec.ids))) <= set(rec.table)
    assert rec.replayed <= len(actions) and sim.state.horizon_deg in (30, 45)


def test_withheld_splits_are_refused() -> None:
    with pytest.raises(ValueError, match='never used'):
        dataset.DatasetConfig(split='alfred_valid_unseen')


def _arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def needs_alfred(test: Callable[..., None]) -> Callable[..., None]:
    for mark in NEEDS_ALFRED:
        test = mark(test)
    return test


@needs_alfred
def test_render_is_deterministic_resumable_and_readable(tmp_path: Path) -> None:
    config = dataset.DatasetConfig(trajectories=2, sampled_poses=1, size=32,
                                   shard_trajectories=1)
    one = dataset.render(config, tmp_path / 'one', workers=1, progress=False)
    two = dataset.render(config, tmp_path / 'two', workers=2, progress=False)
    assert one['totals'] == {**two['totals'], 'bytes': one['totals']['bytes']}
    for name in one['shards']:
        a = _arrays(tmp_path / 'one' / 'alfred_train' / name)
        b = _arrays(tmp_path / 'two' / 'alfred_train' / name)
        assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    shard_path = tmp_path / 'one' / 'alfred_train' / 'shard_00000.npz'
    stamp = shard_path.stat().st_mtime_ns
    again = dataset.render(config, tmp_path / 'one', workers=1, progress=False)
    assert shard_path.stat().st_mtime_ns == stamp and again['totals'] == one['totals']
    with pytest.raises(ValueError, match='resume'):
        dataset.render(dataset.DatasetConfig(trajectories=3, sampled_poses=1, size=32,
                                             shard_trajectories=1), tmp_path / 'one',
                       workers=1, progress=False)
    shard = dataset.load_shard(shard_path)
    a = shard.arrays
    groups = len(a['patch'])
    assert a['rgb'].shape == (3 * groups, 32, 32, 3) and a['seen'].shape == (groups, 10, 7)
    assert np.array_equal(np.bincount(a['frame_group']), np.full(groups, 3))
    meta = shard.trajectories[0]
    assert meta['floor_plan'].startswith('FloorPlan') and meta['instances']
    types = shard.types(0)
    index = json.loads((tmp_path / 'one' / 'alfred_train' / 'index.json').read_text())
    for iid in np.unique(a['ids'][0]):
        _, type_name, type_index = meta['instances'][str(iid)]
        assert index['types'][type_index] == type_name
        assert (types[a['ids'][0] == iid] == type_index).all()
