"""Procedural scenes: determinism, disjoint splits, and sanity of every room type."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from amslam_common.objects import SMALL_TYPES
from amslam_common.vocabulary import LARGE_TYPES, map_type
from amslam_sim.actions.reachability import interaction_poses
from amslam_sim.render.drawlist import is_hidden, pack
from amslam_sim.render.renderer import CameraConfig, Renderer
from amslam_sim.scenes import procedural
from amslam_sim.scenes.splits import LAYOUT_SPACE, ROOM_TYPES, SPLITS, layout_key
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.world import navigation

REQUIRED = {
    'kitchen': {'CounterTop', 'Cabinet', 'Drawer', 'SinkBasin', 'Faucet', 'StoveBurner',
                'StoveKnob', 'Fridge', 'Microwave', 'GarbageCan'},
    'living_room': {'Sofa', 'CoffeeTable'},
    'bedroom': {'Bed'},
    'bathroom': {'BathtubBasin', 'Toilet', 'CounterTop', 'SinkBasin', 'Faucet', 'TowelHolder',
                 'ToiletPaperHanger'},
}
SAMPLE = [(r * 27 + k) for r in range(4) for k in (0, 1)]   # two train scenes per room type


@cache
def scene(split: str, index: int, seed: int = 0):
    return procedural.scene_for(split, index, seed)


def test_split_table() -> None:
    assert SPLITS == {'train': 108, 'valid_seen': 108, 'valid_unseen': 4, 'test_unseen': 8}
    rooms = [layout_key('train', i).room_type for i in range(108)]
    assert all(rooms.count(r) == 27 for r in ROOM_TYPES)
    assert [layout_key('valid_unseen', i).room_type for i in range(4)] == list(ROOM_TYPES)
    assert {layout_key('valid_seen', i) for i in range(108)} == \
        {layout_key('train', i) for i in range(108)}
    assert LAYOUT_SPACE['valid_unseen'] != LAYOUT_SPACE['train'] != LAYOUT_SPACE['test_unseen']


def test_same_arguments_same_scene_and_frames_bit_for_bit() -> None:
    a, b = procedural.scene_for('train', 30), procedural.scene_for('train', 30)
    assert a.layout_signature() == b.layout_signature()
    assert [(o.object_id, o.instance_id, o.boxes) for o in a.objects.values()] == \
        [(o.object_id, o.instance_id, o.boxes) for o in b.objects.values()]
    frames = []
    for _ in range(2):
        sim = Simulator()
        procedural.start(sim, 'train', 30)
        seq = [sim.observe()]
        for action in ('RotateRight', 'MoveAhead', 'LookDown', 'RotateLeft', 'MoveAhead'):
            sim.step(action)
            seq.append(sim.observe())
        frames.append(seq)
    for f1, f2 in zip(*frames, strict=True):
        assert np.array_equal(f1.rgb, f2.rgb) and np.array_equal(f1.depth, f2.depth)
        assert np.array_equal(f1.instance_ids, f2.instance_ids)


def _small(s) -> set[tuple[str, tuple]]:
    return {(o.object_type, o.bbox.lo) for o in s.objects.values() if o.kind.pickupable}


@pytest.mark.parametrize('index', [5, 40, 60, 100])
def test_seed_and_valid_seen_change_the_arrangement_not_the_layout(index: int) -> None:
    train, seeded, seen = scene('train', index), scene('train', index, 7), \
        scene('valid_seen', index)
    assert train.layout_signature() == seeded.layout_signature() == seen.layout_signature()
    assert _small(train) != _small(seeded) and _small(train) != _small(seen)


@pytest.mark.slow
def test_unseen_layouts_never_appear_in_train() -> None:
    train = {scene('train', i).layout_signature() for i in range(108)}
    assert len(train) == 108
    unseen = [scene(s, i).layout_signature() for s in ('valid_unseen', 'test_unseen')
              for i in range(SPLITS[s])]
    assert len(set(unseen)) == len(unseen)
    assert not train & set(unseen)


def test_unlimited_training_layouts() -> None:
    train = {scene('train', i).layout_signature() for i in range(0, 108, 27)}
    extra = procedural.layout_scene('kitchen', 1000)
    assert extra.layout_signature() not in train
    assert procedural.layout_scene('kitchen', 0).layout_signature() == \
        scene('train', 0).layout_signature()
    assert procedural.layout_scene('bathroom', -5).room_type == 'bathroom'


@pytest.mark.parametrize('index', SAMPLE)
def test_scene_sanity(index: int) -> None:
    s = scene('train', index)
    lo, hi = s.shell.bounds.lo, s.shell.bounds.hi
    assert hi[0] - lo[0] <= 8.0 and hi[1] - lo[1] <= 8.0
    types = {o.object_type for o in s.objects.values()}
    assert REQUIRED[s.room_type] <= types
    assert {'Door', 'Floor', 'Ceiling', 'Wall'} <= types
    if s.room_type in ('living_room', 'bedroom'):
        assert types & {'DeskLamp', 'FloorLamp'}
    grid = navigation.navigable(s)
    st = s.agent_start
    assert navigation.is_free(grid, s.origin, st.i, st.j) and st.horizon_deg == 30
    assert navigation.components(grid) == 1
    shell = {s.shell.floor, s.shell.ceiling, s.shell.wall_east, s.shell.wall_west,
             s.shell.wall_north, s.shell.wall_south}
    for o in s.objects.values():
        if o.object_id in shell:
            continue
        b = o.bbox
        assert all(lo[k] - 1e-6 <= b.lo[k] and b.hi[k] <= hi[k] + 1e-6 for k in range(3)), \
            o.object_id
    _check_contents(s)


def _check_contents(s) -> None:
    for o in s.objects.values():
        if not o.kind.pickupable:
            continue
        assert o.parent is not None or o.kind.floor_standing, o.object_id
        if o.parent is None:
            continue
        p = s.get(o.parent).closed_bbox
        cx, cy = o.bbox.centre[:2]
        assert p.lo[0] <= cx <= p.hi[0] and p.lo[1] <= cy <= p.hi[1], o.object_id
        assert o.bbox.lo[2] >= p.lo[2] - 1e-6, o.object_id
        siblings = [c for c in s.children(o.parent) if c is not o and c.kind.pickupable
                    and abs(c.bbox.lo[2] - o.bbox.lo[2]) < 0.01]
        assert not any(c.bbox.overlaps_xy(*o.bbox.lo[:2], *o.bbox.hi[:2]) for c in siblings)


def test_object_variety() -> None:
    all_types: set[str] = set()
    counts = []
    for index in SAMPLE:
        s = scene('train', index)
        all_types |= {o.object_type for o in s.objects.values()}
        per_type = [o.object_type for o in s.objects.values() if o.object_type in SMALL_TYPES]
        counts.append(max(per_type.count(t) for t in set(per_type)))
    assert len(all_types & set(SMALL_TYPES)) >= 30
    assert max(counts) >= 2                               # several instances of a type occur
    hidden = sum(is_hidden(scene('train', i), o) for i in SAMPLE
                 for o in scene('train', i).objects.values())
    assert hidden > 0                                     # some start inside closed receptacles


def test_large_types_all_occur_in_the_train_split() -> None:
    seen: set[str] = set()
    for i in range(0, 108, 3):
        seen |= {map_type(o.object_type) for o in scene('train', i).objects.values()}
    assert set(LARGE_TYPES) <= seen


@pytest.mark.parametrize('index', SAMPLE)
def test_every_receptacle_is_reachable(index: int) -> None:
    s = scene('train', index)
    renderer = Renderer(CameraConfig(width=150, height=150))
    packed = pack(s)
    start = (s.agent_start.i, s.agent_start.j)
    missing = []
    for o in s.objects.values():
        fixed = o.kind.receptacle and not o.kind.movable_receptacle
        wanted = (fixed or o.kind.toggleable or o.kind.openable) and not is_hidden(s, o)
        if wanted and not interaction_poses(s, renderer, o.object_id, start=start,
                                            packed=packed):
            missing.append(o.object_id)
    assert not missing, f'{s.name}: not reachable: {missing}'


@pytest.mark.parametrize('index', [0, 1])
def test_contents_of_closed_receptacles_are_reachable_once_open(index: int) -> None:
    s = scene('train', index).copy()
    for o in s.objects.values():
        if o.kind.openable and o.object_type != 'Box':
            o.is_open = True                              # contents stay in place (not drawers)
    s.touch()
    renderer = Renderer(CameraConfig(width=150, height=150))
    packed = pack(s)
    inside = [o for o in s.objects.values() if o.kind.pickupable and o.parent
              and s.get(o.parent).kind.openable and s.get(o.parent).object_type != 'Drawer']
    assert inside
    missing = [o.object_id for o in inside
               if not interaction_poses(s, renderer, o.object_id, packed=packed)]
    assert len(missing) <= len(inside) // 4, missing


def test_seed_spaces_are_disjoint_streams() -> None:
    from amslam_sim.scenes.splits import LayoutKey, layout_rng

    firsts = {space: layout_rng(LayoutKey(space, 'kitchen', 0), 0).integers(2**62)
              for space in ('train', 'valid_unseen', 'test_unseen')}
    assert len(set(firsts.values())) == 3
    assert layout_rng(LayoutKey('train', 'kitchen', 0), 0).integers(2**62) == firsts['train']


_DIGEST = '''
import hashlib
from amslam_sim.scenes import procedural
from amslam_sim.simulator import SimConfig, Simulator
sim = Simulator()
procedural.start(sim, 'valid_unseen', 1, seed=3)
h = hashlib.sha256()
for action in ('RotateLeft', 'MoveAhead', 'LookDown'):
    sim.step(action)
    obs = sim.observe()
    h.update(obs.rgb.tobytes() + obs.depth.tobytes() + obs.instance_ids.tobytes())
h.update(repr(sorted(sim.instance_table().items())).encode())
print(h.hexdigest())
'''


def test_frames_are_identical_across_processes() -> None:
    import os
    import subprocess
    import sys

    digests = set()
    for hash_seed in ('1', '2'):
        env = dict(os.environ, PYTHONHASHSEED=hash_seed)
        out = subprocess.run([sys.executable, '-c', _DIGEST], env=env, check=True,
                             capture_output=True, text=True, timeout=120)
        digests.add(out.stdout.strip())
    assert len(digests) == 1


@pytest.mark.parametrize('index', [2, 55])
def test_contents_can_be_reached_after_opening_with_the_action(index: int) -> None:
    sim = Simulator(SimConfig(width=150, height=150))
    procedural.start(sim, 'train', index)
    found = total = 0
    for d in [o for o in sim.scene.objects.values() if o.kind.openable and not o.kind.pickupable]:
        kids = [c.object_id for c in sim.scene.children(d.object_id) if c.kind.pickupable]
        if not kids:
            continue
        snap = sim.snapshot()
        poses = sim.interaction_poses(d.object_id)
        assert poses, d.object_id
        sim.set_agent_pose(poses[0])
        r = sim.step('OpenObject', sim.object_mask(d.object_id))
        assert r.success, r.message
        total += len(kids)
        found += sum(bool(sim.interaction_poses(k)) for k in kids)
        sim.restore(snap)
    assert total and found >= 0.9 * total
