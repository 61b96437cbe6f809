"""The varied appearance: materials by family, texture fixed to objects, lighting, sensor noise,
determinism, and ground truth that does not depend on any of it."""

from __future__ import annotations

import numpy as np
import pytest
from simtest_helpers import cells, room, start

from amslam_common.objects import TYPE_NAMES
from amslam_sim.benchmark import registry as benchmark
from amslam_sim.benchmark.goals import evaluate
from amslam_sim.render import materials as mat
from amslam_sim.render.appearance import (
    NOISE_MAX,
    Appearance,
    add_sensor_noise,
    kelvin_tint,
)
from amslam_sim.render.drawlist import pack
from amslam_sim.render.renderer import CameraConfig, CameraPose, Renderer
from amslam_sim.render.surface import WORLD_SHIFT
from amslam_sim.render.textures import LEVELS, PATTERNS, TEXELS, TEXELS_PER_M, atlas
from amslam_sim.scenes import procedural
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.world.scene import Pose, Scene, SceneObject

EYE = 1.5


def test_every_type_has_a_family_and_families_are_shared() -> None:
    assert mat.unassigned_types() == ()
    members: dict[str, list[str]] = {}
    for t in TYPE_NAMES:
        members.setdefault(mat.family_of(t).name, []).append(t)
    for name, fam in mat.FAMILIES.items():
        assert len(fam.patterns) >= 2, name
        assert all(p in PATTERNS for p in fam.patterns), name
        if name not in ('paint', 'flooring', 'ceiling'):
            assert len(members[name]) >= 2, name
    assert mat.family_of('Cabinet') is mat.family_of('Drawer')
    assert mat.family_of('Mug') is mat.family_of('Bowl')


def test_atlas_patterns_use_the_levels_and_differ() -> None:
    tiles = atlas().reshape(len(PATTERNS), TEXELS, TEXELS)
    assert tiles.max() < LEVELS
    assert all(tile.std() > 0 for tile in tiles)
    assert len({tile.tobytes() for tile in tiles}) == len(PATTERNS)


def _colours(object_type: str, n: int) -> np.ndarray:
    """[n, 3] main colours (RGB [0, 1]) of one instance each in n different episodes."""
    out = []
    for k in range(n):
        look = Appearance(f'family-test/{k}')
        obj = SceneObject(f'{object_type}|{k}', object_type, shape=[])
        out.append(look.material(obj).side.hi)
    return np.array(out)


def _colour_accuracy(a: np.ndarray, b: np.ndarray, levels: int = 4) -> float:
    """Accuracy of the best colour-bin classifier telling samples a from samples b (coarse bins,
    so that it measures the distributions, not the samples)."""
    def hist(x: np.ndarray) -> np.ndarray:
        q = np.minimum((x * levels).astype(int), levels - 1)
        return np.bincount((q[:, 0] * levels + q[:, 1]) * levels + q[:, 2],
                           minlength=levels ** 3)
    ha, hb = hist(a), hist(b)
    return float(np.maximum(ha, hb).sum() / (len(a) + len(b)))


@pytest.mark.parametrize(('first', 'second'), [('Cabinet', 'Drawer'), ('Mug', 'Bowl'),
                                                ('Apple', 'Tomato'), ('Fridge', 'Microwave')])
def test_colour_does_not_tell_the_types_of_a_family_apart(first: str, second: str) -> None:
    a, b = _colours(first, 600), _colours(second, 600)
    assert _colour_accuracy(a, b) < 0.6
    assert _colour_accuracy(a, _colours('Lettuce' if first != 'Apple' else 'Sofa', 600)) > 0.7


@pytest.mark.parametrize(('object_type', 'least'), [('Mug', 4), ('Cabinet', 4), ('Pillow', 15)])
def test_two_instances_of_one_type_can_differ(object_type: str, least: int) -> None:
    differing = 0
    for k in range(20):
        look = Appearance(f'instances/{k}')
        two = [look.material(SceneObject(f'{object_type}|{j}', object_type, shape=[])).side.hi
               for j in range(2)]
        differing += float(np.abs(two[0] - two[1]).max()) > 0.1
    assert differing >= least


def test_slices_look_like_the_whole() -> None:
    look = Appearance('slices')
    whole = look.material(SceneObject('Apple|1|2|3', 'Apple', shape=[]))
    piece = look.material(SceneObject('Apple|1|2|3|AppleSliced_2', 'AppleSliced', shape=[]))
    other = look.material(SceneObject('Apple|4|5|6', 'Apple', shape=[]))
    assert piece is whole and other is not whole


def test_lighting_and_walls_vary_per_episode() -> None:
    looks = [Appearance.for_episode('alfred_train', k, 0, f'alfred/FloorPlan{k}')
             for k in range(8)]
    assert len({lk.lighting for lk in looks}) == 8
    walls = {tuple(np.round(lk.material(SceneObject('Wall|n', 'Wall', shape=[])).side.hi, 3))
             for lk in looks}
    floors = {tuple(np.round(lk.material(SceneObject('Floor|0', 'Floor', shape=[])).side.hi, 3))
              for lk in looks}
    assert len(walls) >= 6 and len(floors) >= 6
    warm, cool = kelvin_tint(2700), kelvin_tint(7500)
    assert warm[0] > 1 > warm[2] and cool[2] > 1 > cool[0]


def _walk(appearance: str, split: str = 'train', index: int = 3, seed: int = 1,
          size: int = 96) -> list:
    sim = Simulator(SimConfig(width=size, height=size, appearance=appearance))
    procedural.start(sim, split, index, seed)
    frames = [sim.observe()]
    for action in ('RotateRight', 'MoveAhead', 'LookDown', 'RotateLeft', 'MoveAhead', 'LookUp'):
        sim.step(action)
        frames.append(sim.observe())
    return frames


def test_varied_is_deterministic_in_split_index_seed() -> None:
    a, b = _walk('varied'), _walk('varied')
    assert all(np.array_equal(x.rgb, y.rgb) for x, y in zip(a, b, strict=True))
    other = _walk('varied', seed=2)
    assert not np.array_equal(a[0].rgb, other[0].rgb)


def test_ground_truth_is_the_same_flat_and_varied() -> None:
    flat, varied = _walk('flat'), _walk('varied')
    for f, v in zip(flat, varied, strict=True):
        assert np.array_equal(f.depth, v.depth)
        assert np.array_equal(f.instance_ids, v.instance_ids)
        assert not np.array_equal(f.rgb, v.rgb)


def _replay_goals(appearance: str, index: int) -> tuple[int, int, list[bool]]:
    ep = benchmark.episode('train', index, 0)
    sim = Simulator(SimConfig(appearance=appearance))
    sim.reset_scene(ep.scene, 'train', index, 0)
    outcomes = []
    for act in ep.task.expert_actions:
        mask = None if not act.object_id else sim.object_mask(act.object_id)
        outcomes.append(sim.step(act.action, mask).success)
    status = evaluate(sim, ep.task)
    return status.met, status.total, outcomes


@pytest.mark.parametrize('index', [0, 7])
def test_goal_conditions_are_the_same_flat_and_varied(index: int) -> None:
    assert _replay_goals('flat', index) == _replay_goals('varied', index)


def test_sensor_noise_is_bounded_zero_mean_and_fixed_by_seed_and_step() -> None:
    rgb = np.full((64, 64, 3), 128, dtype=np.uint8)
    a, b, c = (add_sensor_noise(rgb, 5, 3), add_sensor_noise(rgb, 5, 3),
               add_sensor_noise(rgb, 5, 4))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert not np.array_equal(a, add_sensor_noise(rgb, 5, 3, 'another view'))
    diff = a.astype(int) - 128
    assert np.abs(diff).max() <= NOISE_MAX and abs(diff.mean()) < 0.2 and diff.std() > 1


def test_noise_changes_with_the_step_not_with_observing_twice() -> None:
    sim = Simulator(SimConfig(width=64, height=64))
    procedural.start(sim, 'train', 2)
    first = sim.observe().rgb.copy()
    assert np.array_equal(sim.observe().rgb, first)
    sim.step('RotateLeft')
    sim.step('RotateRight')                      # the same view, two steps later
    again = sim.observe().rgb
    assert not np.array_equal(again, first)
    assert np.abs(again.astype(int) - first).max() <= 2 * NOISE_MAX


def test_unknown_appearance_is_refused() -> None:
    with pytest.raises(ValueError, match='varied, flat'):
        SimConfig(appearance='shiny')


# -- texture fixed to the object ---------------------------------------------------------------
def _room_with_cabinet() -> tuple[Scene, str]:
    b = room(24, 24)
    cab = b.add('Cabinet', cells(10, 14, 14, 16), height=1.2)
    return b.build(Pose(12, 8, 0)), cab.object_id


def _render(scene: Scene, look: Appearance, pose: CameraPose, size: int = 160):
    return Renderer(CameraConfig(size, size)).render(pack(scene, look), pose)


def test_texture_moves_with_the_object_not_with_the_camera() -> None:
    scene, cab = _room_with_cabinet()
    look = Appearance('fixed-texture')
    before = _render(scene, look, CameraPose(3.0, 2.0, EYE, 0, 15))
    scene.move(cab, (0.5, 0.25, 0.0))
    after = _render(scene, look, CameraPose(3.5, 2.25, EYE, 0, 15))
    iid = scene.get(cab).instance_id
    sel = before.instance_ids == iid
    assert sel.sum() > 1000 and np.array_equal(sel, after.instance_ids == iid)
    same = np.all(before.rgb[sel] == after.rgb[sel], axis=-1)
    assert same.mean() > 0.99
    assert len(np.unique(before.rgb[sel], axis=0)) > 4      # it is textured


def _texel_keys(r: Renderer, frame) -> tuple[np.ndarray, np.ndarray]:
    """([K, 4] (instance, face, s texel, u texel) keys, bool [K] 'well inside its texel') of
    every pixel, from float64 hit points (the renderer works in float32: texel borders may
    round either way, so only texel interiors are compared)."""
    sel = np.ones(frame.depth.shape, bool)
    p = r.world_points(frame.pose, frame.depth, sel) * TEXELS_PER_M + WORLD_SHIFT
    top = frame.face[sel] >= 4
    s = np.where(top, p[:, 0], p[:, 0] + p[:, 1])
    u = np.where(top, p[:, 1] + p[:, 2], p[:, 2])
    inner = (np.abs(s - np.floor(s) - 0.5) < 0.3) & (np.abs(u - np.floor(u) - 0.5) < 0.3)
    keys = np.stack([frame.instance_ids[sel], frame.face[sel], np.floor(s), np.floor(u)], 1)
    return keys.astype(np.int64), inner


def test_two_views_of_a_surface_point_agree() -> None:
    scene, _ = _room_with_cabinet()
    look = Appearance('two-views')
    r = Renderer(CameraConfig(160, 160))
    packed = pack(scene, look)
    views = [r.render(packed, CameraPose(x, y, EYE, rot, h))
             for x, y, rot, h in ((3.0, 2.0, 0, 30), (3.5, 1.5, 0, 45), (1.25, 3.0, 90, 45))]
    keys, inner = _texel_keys(r, views[0])
    rgb = views[0].rgb.reshape(-1, 3)
    seen = {tuple(k): tuple(c) for k, c in zip(keys[inner], rgb[inner], strict=True)}
    for view in views[1:]:
        keys, inner = _texel_keys(r, view)
        rgb = view.rgb.reshape(-1, 3)
        pairs = [(seen[tuple(k)], tuple(c)) for k, c in zip(keys[inner], rgb[inner], strict=True)
                 if tuple(k) in seen]
        agree = sum(a == b for a, b in pairs)
        assert agree > 200 and len(pairs) - agree <= 0.01 * agree


def test_flat_keeps_the_flat_colours() -> None:
    scene, cab = _room_with_cabinet()
    sim = start(scene, Pose(12, 8, 0), appearance='flat')
    obs = sim.observe()
    iid = sim.scene.get(cab).instance_id
    assert len(np.unique(obs.rgb[obs.instance_ids == iid], axis=0)) <= 3   # one per face seen


def test_the_docs_grid_shows_flat_and_varied(monkeypatch) -> None:
    from amslam_sim.tools import appearance_grid

    monkeypatch.setattr(appearance_grid.alfred_data, 'has_data', lambda: False)
    picture = appearance_grid.grid(size=24)
    label = appearance_grid.LABEL_PX
    assert picture.shape == (3 * label + 2 * 24, 5 * 24, 3)
    flat, varied = picture[2 * label:2 * label + 24], picture[3 * label + 24:]
    assert not np.array_equal(flat, varied)


def test_sim_speed_reports_both_appearances(capsys) -> None:
    import json

    from amslam_sim.tools import sim_speed

    sim_speed.main(['--steps', '4'])
    out = json.loads(capsys.readouterr().out)
    assert out['flat_steps_per_s_300'] > 0 and out['varied_over_flat_300'] > 0
    assert set(out['cpu_time']['300']['per_room']) == {'varied', 'flat'}
