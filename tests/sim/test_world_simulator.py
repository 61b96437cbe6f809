"""Simulator API: navigation, bad inputs, episode limits, snapshots, masks, top-down view."""

from __future__ import annotations

import numpy as np
import pytest
from simtest_helpers import cells, mask_of, room, start

from amslam_sim.errors import SceneIndexError, SimError, UnknownSplitError
from amslam_sim.render.topdown import write_png
from amslam_sim.scenes import procedural
from amslam_sim.simulator import SimConfig, Simulator, StepError
from amslam_sim.world.scene import Pose


def small_world(**config: object):
    b = room(12, 12)
    table = b.add('DiningTable', cells(4, 8, 8, 10), height=0.75)
    apple = b.add('Apple', (1.3, 2.0, 1.38, 2.08), z0=0.751, parent=table.object_id)
    return start(b, Pose(5, 5, 0, 30), **config), table, apple


def test_navigation_moves_turns_and_tilts() -> None:
    sim, _, _ = small_world()
    s = sim.state
    assert (s.x, s.y, s.rotation_deg, s.horizon_deg) == (1.25, 1.25, 0, 30)
    assert sim.step('MoveAhead').success and sim.state.y == 1.5
    assert sim.step('RotateRight').success and sim.state.rotation_deg == 90
    assert sim.step('MoveAhead').success and sim.state.x == 1.5
    assert sim.step('RotateLeft').success and sim.step('RotateLeft').success
    assert sim.state.rotation_deg == 270
    assert sim.step('LookUp').success and sim.state.horizon_deg == 15
    assert sim.step('LookDown').success and sim.step('LookDown').success
    assert sim.state.horizon_deg == 45
    assert sim.state.step_count == 8 and sim.state.failure_count == 0


def test_horizon_limits() -> None:
    sim, _, _ = small_world()
    for _ in range(4):
        assert sim.step('LookUp').success
    assert sim.state.horizon_deg == -30
    r = sim.step('LookUp')
    assert not r.success and 'limit -30' in r.message and sim.state.horizon_deg == -30
    for _ in range(6):
        assert sim.step('LookDown').success
    assert sim.state.horizon_deg == 60
    assert not sim.step('LookDown').success


def test_move_into_furniture_or_wall_fails_with_reason() -> None:
    sim, table, _ = small_world()
    assert sim.step('MoveAhead').success and sim.step('MoveAhead').success   # to (5, 7)
    r = sim.step('MoveAhead')
    assert not r.success and table.object_id in r.message
    assert sim.state.y == 1.75
    sim.set_agent_pose(Pose(0, 3, 270, 30))
    r = sim.step('MoveAhead')
    assert not r.success and 'wall' in r.message


def _unchanged(sim: Simulator, before, version: int) -> None:
    assert sim.state == before and sim.scene.version == version


@pytest.mark.parametrize('action, mask, code', [
    ('Jump', None, StepError.UNKNOWN_ACTION),
    ('Stop', None, StepError.UNKNOWN_ACTION),
    ('PickupObject', None, StepError.BAD_MASK),
    ('PickupObject', np.ones((300, 300), dtype=np.uint8), StepError.BAD_MASK),
    ('PickupObject', np.ones((128, 128), dtype=bool), StepError.BAD_MASK),
    ('PickupObject', [[True]], StepError.BAD_MASK),
    ('PickupObject', np.zeros((300, 300), dtype=bool), StepError.EMPTY_MASK),
])
def test_bad_input_is_an_error_that_changes_nothing(action, mask, code) -> None:
    sim, _, _ = small_world()
    before, version = sim.state, sim.scene.version
    r = sim.step(action, mask)
    assert not r.success and r.error == code and r.message
    _unchanged(sim, before, version)


def test_failure_limit_ends_the_episode() -> None:
    sim, _, _ = small_world()
    sim.set_agent_pose(Pose(0, 3, 270, 30))
    for k in range(10):
        r = sim.step('MoveAhead')
        assert not r.success and r.error is None
        assert r.state.done is (k == 9)
    assert sim.state.done_reason == 'max_failures' and sim.state.step_count == 10
    before, version = sim.state, sim.scene.version
    r = sim.step('RotateLeft')
    assert not r.success and r.error == StepError.EPISODE_DONE and 'ended' in r.message
    _unchanged(sim, before, version)


def test_step_limit_ends_the_episode() -> None:
    sim, _, _ = small_world(max_steps=5)
    for _ in range(5):
        assert sim.step('RotateLeft').success
    assert sim.state.done and sim.state.done_reason == 'max_steps'
    assert sim.step('RotateLeft').error == StepError.EPISODE_DONE
    assert sim.state.step_count == 5


def test_failed_interactions_count_as_steps_and_failures() -> None:
    sim, table, _ = small_world()
    r = sim.step('OpenObject', mask_of(sim, table.object_id))
    assert not r.success and r.error is None and 'bad interact mask' in r.message
    assert sim.state.step_count == 1 and sim.state.failure_count == 1


def test_reset_errors_are_value_errors_with_messages() -> None:
    sim = Simulator()
    with pytest.raises(UnknownSplitError, match='unknown split'):
        procedural.start(sim, 'training', 0)
    with pytest.raises(SceneIndexError, match='out of range'):
        procedural.start(sim, 'valid_unseen', 4)
    with pytest.raises(SceneIndexError):
        procedural.start(sim, 'train', -1)
    with pytest.raises(UnknownSplitError, match='room type'):
        procedural.start_layout(sim, 'garage', 0)
    assert issubclass(SceneIndexError, SimError) and issubclass(SimError, ValueError)
    with pytest.raises(SimError, match='reset'):
        _ = sim.state
    assert sim.step('MoveAhead').error == StepError.NO_SCENE


def test_observation_shapes_and_instance_table() -> None:
    sim, _, apple = small_world(width=128, height=96)
    obs = sim.observe()
    assert obs.rgb.shape == (96, 128, 3) and obs.rgb.dtype == np.uint8
    assert obs.depth.shape == (96, 128) and obs.depth.dtype == np.float32
    assert obs.instance_ids.shape == (96, 128) and obs.instance_ids.dtype == np.int32
    table_ids = sim.instance_table()
    assert set(np.unique(obs.instance_ids)) <= set(table_ids)
    iid = sim.scene.get(apple.object_id).instance_id
    assert table_ids[iid].object_id == apple.object_id and table_ids[iid].object_type == 'Apple'
    assert np.array_equal(sim.object_mask(apple.object_id), obs.instance_ids == iid)
    assert apple.object_id in sim.visible_objects()


def test_snapshot_restore_replays_bit_for_bit() -> None:
    sim, _, apple = small_world()
    snap = sim.snapshot()
    frame0 = sim.observe().rgb.copy()
    assert sim.step('MoveAhead').success
    assert sim.step('PickupObject', mask_of(sim, apple.object_id)).success
    sim.restore(snap)
    assert sim.state.held_object is None and sim.state.step_count == 0
    assert np.array_equal(sim.observe().rgb, frame0)
    assert sim.scene.get(apple.object_id).parent is not None
    assert sim.step('MoveAhead').success                   # the snapshot itself is untouched
    sim.restore(snap)
    assert sim.state.y == 1.25


def test_reset_scene_copies_the_scene() -> None:
    b = room(12, 12)
    scene = b.build(Pose(5, 5, 0))
    sim = Simulator()
    sim.reset_scene(scene)
    sim.step('MoveAhead')
    assert sim.scene is not scene and scene.version == 0


def test_set_agent_pose_rejects_bad_poses() -> None:
    sim, _, _ = small_world()
    with pytest.raises(SimError):
        sim.set_agent_pose(Pose(5, 8, 0, 30))         # under the table
    with pytest.raises(SimError):
        sim.set_agent_pose(Pose(5, 5, 45, 30))
    with pytest.raises(SimError):
        sim.set_agent_pose(Pose(5, 5, 0, 75))


def test_topdown_picture(tmp_path) -> None:
    sim, _, _ = small_world()
    img = sim.topdown(cell_px=8)
    assert img.dtype == np.uint8 and img.shape == (96, 96, 3)
    assert (img == (220, 30, 30)).all(axis=-1).any()     # the agent is drawn
    write_png(tmp_path / 'top.png', img)
    assert (tmp_path / 'top.png').stat().st_size > 100


def test_config_is_frozen() -> None:
    with pytest.raises(AttributeError):
        SimConfig().width = 10  # type: ignore[misc]


def test_metadata_and_interaction_poses() -> None:
    sim, table, apple = small_world()
    meta = {m['objectId']: m for m in sim.object_metadata()}
    assert meta[apple.object_id]['parentReceptacles'] == [table.object_id]
    assert apple.object_id in meta[table.object_id]['receptacleObjectIds']
    assert meta[apple.object_id]['visible'] and meta[apple.object_id]['objectType'] == 'Apple'
    assert not meta[apple.object_id]['isPickedUp']
    sim.set_agent_pose(Pose(1, 1, 180, 30))
    poses = sim.interaction_poses(apple.object_id, limit=2)
    assert len(poses) == 2
    sim.set_agent_pose(poses[0])
    assert sim.step('PickupObject', mask_of(sim, apple.object_id)).success


@pytest.mark.slow
def test_bench_prints_the_figures(capsys) -> None:
    import json

    from amslam_sim.tools import sim_speed as bench

    bench.main(['--steps', '4'])
    out = json.loads(capsys.readouterr().out)
    assert {'steps_per_s_300', 'steps_per_s_128', 'scaling_300'} <= set(out)
    assert out['steps_per_s_300'] > 0 and len(out['scaling_300']) == 4
