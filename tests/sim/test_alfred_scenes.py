"""ALFRED replica scenes: navigability, footprints, receptacles, start poses, states."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from amslam_sim.alfred.coords import object_type, thor_position
from amslam_sim.alfred.rects import cells_under
from amslam_sim.world import navigation
from amslam_sim.world.geometry import GRID_M
from tests.support.alfred import NEEDS_ALFRED

pytestmark = NEEDS_ALFRED


@pytest.fixture(scope='module')
def first_of_floor_plan(provider):
    """floor plan -> one of its trajectories (the first in file order, any split)."""
    out = {}
    for split in provider.store.split_names():
        for ref in provider.trajectory_refs(split):
            out.setdefault(ref.floor_plan, ref)
    return out


def _cells(grid: np.ndarray, origin: tuple[int, int]) -> set[tuple[int, int]]:
    return {(int(a) + origin[0], int(b) + origin[1]) for a, b in np.argwhere(grid)}


def test_navigable_is_layout_plus_expert_cells_on_every_floor_plan(provider, first_of_floor_plan):
    plans = provider.store.floor_plans()
    assert len(plans) >= 100
    for fp in plans:
        ev = provider.store.evidence(fp)
        model = provider.model(fp)
        expected = ev.layout | ev.visited | ev.starts
        assert ev.layout <= model.free and ev.visited <= model.free, fp
        traj = provider.store.trajectory(first_of_floor_plan[fp])
        spec = provider.trajectory_episode(traj, 'test', 0)
        navigable = _cells(navigation.navigable(spec.scene), spec.scene.origin)
        assert navigable == expected, f'{fp}: {sorted(navigable ^ expected)[:5]}'


def test_fixed_footprints_never_cover_a_reachable_cell(provider, first_of_floor_plan):
    for fp in provider.store.floor_plans():
        model = provider.model(fp)
        traj = provider.store.trajectory(first_of_floor_plan[fp])
        scene = provider.trajectory_episode(traj, 'test', 0).scene
        movable = {p['objectName'] for p in traj['scene']['object_poses']}
        assert movable
        for oid, spec in model.specs.items():
            for r in spec.rects:
                covered = set(cells_under(r)) & model.free
                assert not covered, f'{fp} {oid} covers {sorted(covered)}'
            for box in scene.get(oid).shape:
                if box.lo[2] < navigation.AGENT_HEIGHT_M:
                    covered = set(cells_under((box.lo[0], box.lo[1], box.hi[0], box.hi[1])))
                    assert not covered & model.free, f'{fp} {oid} box {box}'


def test_every_receptacle_of_the_openable_file_is_in_its_scene(provider, first_of_floor_plan):
    root = provider.store.root
    for fp in ('FloorPlan1', 'FloorPlan201', 'FloorPlan301', 'FloorPlan401'):
        if fp not in first_of_floor_plan:
            continue
        traj = provider.store.trajectory(first_of_floor_plan[fp])
        scene = provider.trajectory_episode(traj, 'test', 0).scene
        openable = json.loads((root / 'layouts' / f'{fp}-openable.json').read_text())
        for oid in openable:
            obj = scene.get(oid)
            assert obj.object_type == object_type(oid)
            assert obj.kind.receptacle, oid
            x, _y, z = thor_position(oid)
            c = obj.bbox.centre
            # near the position in its objectId (cabinet anchors are on the front face)
            assert math.hypot(c[0] - x, c[1] - z) < 1.0, (oid, c)


def test_start_pose_rotation_and_moves_follow_ai2thor(provider):
    from amslam_sim.simulator import Simulator

    sim = Simulator()
    refs = provider.trajectory_refs('alfred_valid_seen')
    seen_rotations = set()
    for ref in refs[:40]:
        traj = provider.store.trajectory(ref)
        spec = provider.trajectory_episode(traj, 'alfred_valid_seen', 0)
        sim.reset_scene(spec.scene)
        ia = traj['scene']['init_action']
        st = sim.state
        assert (round(st.x / GRID_M), round(st.y / GRID_M)) == (round(ia['x'] / GRID_M),
                                                              round(ia['z'] / GRID_M))
        assert st.rotation_deg == round(ia['rotation']) % 360 and st.horizon_deg == 30
        for low in traj['plan']['low_actions']:
            action = low['api_action']['action']
            if action not in ('MoveAhead', 'RotateLeft', 'RotateRight', 'LookUp', 'LookDown'):
                break
            before = sim.state
            assert sim.step(action).success
            if action == 'MoveAhead':
                di, dj = {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}[before.rotation_deg]
                assert sim.state.cell == (before.cell[0] + di, before.cell[1] + dj)
                seen_rotations.add(before.rotation_deg)  # rotation 0 faces +z (north)
                break
    assert seen_rotations


def test_movable_objects_rest_on_their_receptacles(provider):
    refs = provider.trajectory_refs('alfred_valid_seen')
    resting = total = 0
    for ref in refs[::25]:
        traj = provider.store.trajectory(ref)
        scene = provider.trajectory_episode(traj, 'alfred_valid_seen', 0).scene
        for obj in scene.objects.values():
            if not obj.kind.pickupable:
                continue
            total += 1
            z = obj.bbox.lo[2]
            if obj.parent is None:
                resting += z < 0.05  # on the floor
                continue
            parent = scene.get(obj.parent)
            tops = [s.z for s in parent.surfaces] + [parent.bbox.hi[2]]
            resting += any(z >= t - 0.005 for t in tops) and z <= parent.bbox.hi[2] + 0.3
    assert total > 100 and resting / total > 0.95


def test_toggles_dirt_and_open_boxes_are_applied(provider):
    refs = provider.trajectory_refs('alfred_valid_seen')
    dirty_checked = toggled_checked = False
    for ref in refs:
        traj = provider.store.trajectory(ref)
        sc = traj['scene']
        scene = None
        if sc.get('dirty_and_empty') and not dirty_checked:
            scene = provider.trajectory_episode(traj, 'alfred_valid_seen', 0).scene
            dishes = [o for o in scene.objects.values() if o.kind.dirtyable]
            if dishes:
                assert all(o.is_dirty for o in dishes)
                dirty_checked = True
        toggles = {t['objectType']: t['isOn'] for t in sc.get('object_toggles', [])}
        if toggles and not toggled_checked:
            scene = scene or provider.trajectory_episode(traj, 'alfred_valid_seen', 0).scene
            for obj in scene.objects.values():
                if obj.object_type in toggles:
                    assert obj.is_toggled == bool(toggles[obj.object_type])
                    toggled_checked = True
        if scene is not None:
            for box in scene.of_type('Box'):
                assert box.is_open  # ALFRED's experts put things into boxes without opening
        if dirty_checked and toggled_checked:
            break
    assert dirty_checked and toggled_checked


def test_replica_rules_come_from_constants(provider):
    from amslam_common.objects import KINDS
    from amslam_sim.alfred.rules import tables

    t = tables(provider.data_directory)
    for name in t.openable:
        assert KINDS[name].openable, name
    for name in t.sliceable:
        assert KINDS[name].sliceable, name
    for name in t.toggleable:
        assert KINDS[name].toggleable, name
    ref = provider.trajectory_refs('alfred_valid_seen')[0]
    scene = provider.trajectory_episode(provider.store.trajectory(ref), 'x', 0).scene
    assert scene.rules.accepts is not None
    assert scene.rules.accepts['CoffeeMachine'] == t.accepts['CoffeeMachine']
    assert scene.rules.door_sweep_cells == {}
