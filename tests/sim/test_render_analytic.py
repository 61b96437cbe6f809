"""Depth, instance ids and colours of the ray caster against closed-form answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from simtest_helpers import room

from amslam_sim.render.drawlist import pack
from amslam_sim.render.renderer import SHADE, CameraConfig, CameraPose, Renderer
from amslam_sim.world.catalogue import colour
from amslam_sim.world.geometry import Box
from amslam_sim.world.scene import Pose

EYE = 1.5


def _rays(cfg: CameraConfig) -> tuple[np.ndarray, np.ndarray]:
    f = cfg.focal_px
    a = (np.arange(cfg.width) - (cfg.width - 1) / 2) / f
    b = (np.arange(cfg.height) - (cfg.height - 1) / 2) / f
    return a, b


@pytest.mark.parametrize('horizon', [60, 45, 30])
@pytest.mark.parametrize('rotation', [0, 90, 180, 270])
def test_floor_depth_is_closed_form(horizon: int, rotation: int) -> None:
    scene = room(32, 32).build(Pose(16, 16, 0))
    cfg = CameraConfig()
    frame = Renderer(cfg).render(pack(scene), CameraPose(4.0, 4.0, EYE, rotation, horizon))
    _, b = _rays(cfg)
    h = math.radians(horizon)
    dz = -math.sin(h) - b * math.cos(h)             # vertical ray component per row
    expected = np.where(dz < 0, EYE / np.maximum(-dz, 1e-12), np.inf)[:, None]
    floor = frame.instance_ids == scene.get(scene.shell.floor).instance_id
    assert floor[-1].all()                            # the bottom row sees the floor
    err = np.abs(frame.depth - expected)[floor]
    assert err.max() < 1e-4 * expected.max()
    assert (frame.face[floor] == 5).all()             # floor faces up


def test_ceiling_depth_is_closed_form() -> None:
    scene = room(32, 32, height=2.6).build(Pose(16, 16, 0))
    cfg = CameraConfig()
    frame = Renderer(cfg).render(pack(scene), CameraPose(4.0, 4.0, EYE, 0, -30))
    _, b = _rays(cfg)
    h = math.radians(-30)
    dz = -math.sin(h) - b * math.cos(h)
    ceiling = frame.instance_ids == scene.get(scene.shell.ceiling).instance_id
    assert ceiling[0].all()
    expected = np.broadcast_to(((2.6 - EYE) / np.where(dz > 0, dz, np.nan))[:, None],
                               frame.depth.shape)
    assert np.allclose(frame.depth[ceiling], expected[ceiling], rtol=1e-5)


def _box_scene():
    b = room(16, 16)
    obj = b.add('Cabinet', (0.9, 3.0, 1.6, 3.5), height=2.0)   # solid while closed; above eye
    return b.build(Pose(5, 4, 0)), obj


def test_box_front_face_depth_and_silhouette_are_exact() -> None:
    scene, cab = _box_scene()
    box = cab.shape[0]
    cfg = CameraConfig()
    x, y = 1.25, 1.0
    frame = Renderer(cfg).render(pack(scene), CameraPose(x, y, EYE, 0, 0))
    a, b = _rays(cfg)
    t = box.lo[1] - y                                   # planar depth of the front plane
    hit_x = x + t * a[None, :]
    hit_z = EYE - t * b[:, None]
    expected = ((box.lo[0] < hit_x) & (hit_x < box.hi[0]) & (box.lo[2] < hit_z)
                & (hit_z < box.hi[2]))
    got = frame.instance_ids == cab.instance_id
    assert (got == expected).all()
    assert np.allclose(frame.depth[got], t, atol=1e-5)
    assert (frame.face[got] == 2).all()                 # the face whose normal points south
    shaded = np.rint(np.array(colour('Cabinet')) * SHADE[2])
    assert (frame.rgb[got] == shaded.astype(np.uint8)).all()


def test_box_seen_from_each_side_has_the_same_depth() -> None:
    b = room(16, 16)
    obj = b.add('Cabinet', (1.5, 1.5, 2.0, 2.0), height=2.0)
    scene = b.build(Pose(1, 1, 0))
    r = Renderer(CameraConfig(width=64, height=64))
    packed = pack(scene)
    centre_px = []
    views = {0: (1.75, 0.5), 90: (0.5, 1.75), 180: (1.75, 3.0), 270: (3.0, 1.75)}
    for rot, (x, y) in views.items():
        frame = r.render(packed, CameraPose(x, y, EYE, rot, 0))
        sel = frame.instance_ids == obj.instance_id
        centre_px.append(int(sel.sum()))
        assert np.allclose(frame.depth[sel], 1.0, atol=0.011)  # front at 1.0 (1.01 behind)
    assert max(centre_px) - min(centre_px) <= 64   # same silhouette up to a row / column


def test_nearer_box_hides_farther_one_and_ids_match_depth() -> None:
    b = room(16, 16)
    far = b.add('Fridge', (0.5, 3.0, 2.0, 3.5), height=1.8)
    near = b.add('Cabinet', (1.0, 2.0, 1.5, 2.2), height=1.0)
    scene = b.build(Pose(5, 4, 0))
    frame = Renderer(CameraConfig()).render(pack(scene), CameraPose(1.25, 1.0, EYE, 0, 15))
    near_px = frame.instance_ids == near.instance_id
    far_px = frame.instance_ids == far.instance_id
    assert near_px.any() and far_px.any()
    assert frame.depth[near_px].max() < frame.depth[far_px].min()


def test_every_pixel_hits_something_with_a_nonzero_id() -> None:
    scene, _ = _box_scene()
    r = Renderer(CameraConfig(width=96, height=96))
    for rot in (0, 90, 180, 270):
        for h in (-30, 0, 60):
            f = r.render(pack(scene), CameraPose(2.0, 2.0, EYE, rot, h))
            assert (f.instance_ids > 0).all()
            assert np.isfinite(f.depth).all() and (f.depth > 0).all()
            assert f.rgb.dtype == np.uint8 and f.rgb.shape == (96, 96, 3)


def test_box_behind_the_camera_is_not_drawn() -> None:
    b = room(16, 16)
    behind = b.add('Cabinet', (1.0, 0.2, 1.5, 0.4), height=1.0)
    scene = b.build(Pose(5, 4, 0))
    f = Renderer(CameraConfig()).render(pack(scene), CameraPose(1.25, 1.0, EYE, 0, 30))
    assert not (f.instance_ids == behind.instance_id).any()


def test_rendering_is_deterministic() -> None:
    scene, _ = _box_scene()
    r1, r2 = Renderer(CameraConfig()), Renderer(CameraConfig())
    pose = CameraPose(2.0, 1.0, EYE, 0, 30)
    f1, f2 = r1.render(pack(scene), pose), r2.render(pack(scene), pose)
    for k in ('rgb', 'depth', 'instance_ids'):
        assert np.array_equal(getattr(f1, k), getattr(f2, k))


def test_reach_is_horizontal_distance() -> None:
    scene, cab = _box_scene()
    f = Renderer(CameraConfig()).render(pack(scene), CameraPose(1.25, 1.0, EYE, 0, 30))
    sel = f.instance_ids == cab.instance_id
    # every pixel of the cabinet's front face is 2 m north of the camera; reach >= that
    front = sel & (f.face == 2)
    assert np.allclose(f.reach[front].min(), 2.0, atol=0.01)


def test_box_geometry_rejects_inverted_boxes() -> None:
    with pytest.raises(ValueError):
        Box.of(1, 0, 0, 0, 1, 1)


def test_world_points_lie_on_the_surfaces_they_hit() -> None:
    scene, cab = _box_scene()
    r = Renderer(CameraConfig(width=120, height=120))
    pose = CameraPose(1.25, 1.0, EYE, 0, 30)
    f = r.render(pack(scene), pose)
    floor = f.instance_ids == scene.get(scene.shell.floor).instance_id
    assert np.allclose(r.world_points(pose, f.depth, floor)[:, 2], 0.0, atol=1e-4)
    front = (f.instance_ids == cab.instance_id) & (f.face == 2)
    assert np.allclose(r.world_points(pose, f.depth, front)[:, 1], cab.shape[0].lo[1], atol=1e-4)
    for rot in (90, 180, 270):
        p = CameraPose(2.0, 2.0, EYE, rot, 45)
        g = r.render(pack(scene), p)
        fl = g.instance_ids == scene.get(scene.shell.floor).instance_id
        pts = r.world_points(p, g.depth, fl)
        assert np.allclose(pts[:, 2], 0.0, atol=1e-4)
        assert np.allclose(np.hypot(pts[:, 0] - 2.0, pts[:, 1] - 2.0), g.reach[fl], atol=1e-4)
