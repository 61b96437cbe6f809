"""Dataset export: traj_data.json, frames, instance ids, the ground-truth top-down map."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from simtest_helpers import cells, room

from amslam_common.vocabulary import MAP_CHANNELS, NAVIGABLE_CHANNEL, map_channel
from amslam_sim.benchmark import registry as benchmark
from amslam_sim.render.gt_semantic_map import map_to_world_cells, semantic_map, world_to_map_cell
from amslam_sim.tools.export_dataset import main
from amslam_sim.world.scene import Pose


@pytest.fixture(scope='module')
def exported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp('ds')
    assert main(['--split', 'valid_unseen', '--tasks', '2', '--start', '1', '--out', str(out),
                 '--frames']) == 0
    return out / 'valid_unseen'


def test_index_and_traj_data(exported: Path) -> None:
    index = json.loads((exported / 'index.json').read_text())
    assert index['split'] == 'valid_unseen' and len(index['tasks']) == 2
    for entry in index['tasks']:
        data = json.loads((exported / entry['path'] / 'traj_data.json').read_text())
        ep = benchmark.episode('valid_unseen', data['scene']['index'], 0)
        task = ep.task
        assert data['task_id'] == task.task_id and data['task_type'] == task.task_type
        assert data['pddl_params']['object_target'] == task.pddl.object_target
        assert data['scene']['scene_id'] == task.scene_id
        assert data['scene']['agent_start']['i'] == ep.scene.agent_start.i
        high, low = data['plan']['high_pddl'], data['plan']['low_actions']
        assert [h['type'] for h in high] == [sg.type for sg in task.subgoals]
        assert [a['action'] for a in low] == [a.action for a in task.expert_actions]
        assert [a['high_idx'] for a in low] == [a.subgoal_index for a in task.expert_actions]
        ann = data['turk_annotations']['anns'][0]
        assert ann['task_desc'] == task.goal_text and len(ann['high_descs']) == len(high)
        assert data['expert_steps'] == len(low)
        assert data['replay']['success'] and data['replay']['first_failed_action'] == -1
        assert data['replay']['goal_conditions_met'] == data['replay']['goal_conditions_total']
        assert data['frames']['count'] == len(low) + 1


def test_frames_depth_and_instance_ids(exported: Path) -> None:
    task_dir = next(p for p in exported.iterdir() if p.is_dir())
    data = json.loads((task_dir / 'traj_data.json').read_text())
    n = data['frames']['count']
    pngs = sorted((task_dir / 'rgb').glob('*.png'))
    assert len(pngs) == n
    img = cv2.imread(str(pngs[0]))
    assert img.shape == (300, 300, 3)
    arrays = np.load(task_dir / 'frames.npz')
    assert arrays['depth'].shape == (n, 300, 300) and arrays['depth'].dtype == np.float16
    assert arrays['instance_ids'].shape == (n, 300, 300)
    assert float(arrays['depth'].min()) > 0 and int(arrays['instance_ids'].min()) > 0
    table = json.loads((task_dir / 'instance_table.json').read_text())
    assert {int(k) for k in table} >= set(np.unique(arrays['instance_ids'][0]).tolist())
    gt = np.load(task_dir / 'semantic_map.npz')
    assert gt['map'].shape == (len(MAP_CHANNELS), 37, 37)
    assert list(gt['channels']) == list(MAP_CHANNELS)
    assert gt['map'][NAVIGABLE_CHANNEL, 18, 18] == 1, 'the start cell is navigable'


def test_ground_truth_map_frame() -> None:
    b = room(20, 20)
    fridge = b.add('Fridge', cells(8, 15, 11, 18), height=1.8, facing_deg=180)
    scene = b.build(Pose(9, 5, 0, 30))
    m = semantic_map(scene)
    ch = map_channel('Fridge')
    rows, cols = np.nonzero(m[ch])
    # Facing north: the fridge (cells i 8..10, j 15..17) lies 10..12 rows ahead, cols 17..19.
    assert set(rows.tolist()) == {18 - 10, 18 - 11, 18 - 12}
    assert set(cols.tolist()) == {17, 18, 19}
    turned = semantic_map(scene, Pose(9, 5, 90, 30))  # facing east: the fridge on the left
    rows, cols = np.nonzero(turned[ch])
    assert set(cols.tolist()) == {18 - 10, 18 - 11, 18 - 12}
    assert not m[NAVIGABLE_CHANNEL][rows.min():rows.max() + 1, :].all()
    del fridge


@pytest.mark.parametrize('rot', (0, 90, 180, 270))
def test_map_cells_round_trip_and_agree_with_the_mapping_frame(rot: int) -> None:
    start = Pose(7, -3, rot, 30)
    wi, wj = map_to_world_cells(start)
    assert (wi[18, 18], wj[18, 18]) == (7, -3)
    for row, col in ((0, 0), (5, 30), (36, 2), (18, 18)):
        assert world_to_map_cell(start, int(wi[row, col]), int(wj[row, col])) == (row, col)
    mf = pytest.importorskip('amslam_common.map_frame')
    for row, col in ((0, 0), (5, 30), (36, 2)):
        pose = mf.world_to_map((wi[row, col] * 0.25, wj[row, col] * 0.25, rot),
                               (start.i * 0.25, start.j * 0.25, rot))
        assert (pose.row, pose.col) == (row, col)
