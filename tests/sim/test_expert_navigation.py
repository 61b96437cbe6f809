"""Shortest paths over (x, y, r), interaction-pose candidates, and the oracle navigation service
(current state -> a subgoal's interaction pose, optionally perturbed)."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from amslam_sim.actions.interaction_pose import HORIZONS, _frustum_mask, in_frustum
from amslam_sim.actions.pathfinding import distances, horizon_actions
from amslam_sim.benchmark import registry as benchmark
from amslam_sim.expert.demonstrations import (
    distance_field,
    first_primitive,
    navigation_to_subgoal,
    subgoal_source,
)
from amslam_sim.simulator import Simulator
from amslam_sim.world.geometry import heading
from amslam_sim.world.scene import SceneObject


def brute_force(grid: np.ndarray, start: tuple[int, int, int]) -> np.ndarray:
    ni, nj = grid.shape
    d = np.full((ni, nj, 4), -1)
    d[start[0], start[1], start[2] // 90] = 0
    todo = deque([(start[0], start[1], start[2] // 90)])
    while todo:
        a, b, k = todo.popleft()
        da, db = heading(k * 90)
        for na, nb, nk in ((a + da, b + db, k), (a, b, (k + 1) % 4), (a, b, (k - 1) % 4)):
            if 0 <= na < ni and 0 <= nb < nj and grid[na, nb] and d[na, nb, nk] < 0:
                d[na, nb, nk] = d[a, b, k] + 1
                todo.append((na, nb, nk))
    return d


def walk(grid: np.ndarray, state: tuple[int, int, int], actions: list[str]) -> tuple[int, ...]:
    a, b, r = state
    for act in actions:
        if act == 'MoveAhead':
            da, db = heading(r)
            a, b = a + da, b + db
            assert grid[a, b], 'the path walks into a blocked cell'
        else:
            r = (r + (90 if act == 'RotateRight' else -90)) % 360
    return a, b, r


@pytest.mark.parametrize('seed', range(4))
def test_distances_are_exact_and_paths_realise_them(seed: int) -> None:
    rng = np.random.default_rng(seed)
    grid = rng.random((17, 13)) > 0.3
    grid[2, 3] = True
    field = distances(grid, (0, 0), (2, 3, 90))
    assert np.array_equal(field.dist, brute_force(grid, (2, 3, 90)))
    goals = np.argwhere(field.dist >= 0)
    for a, b, k in goals[rng.permutation(len(goals))[:25]]:
        actions = field.actions_to(int(a), int(b), int(k) * 90)
        assert len(actions) == field.dist[a, b, k]
        assert walk(grid, (2, 3, 90), actions) == (a, b, k * 90)


def test_origin_offset_blocked_cells_and_unreachable_goals() -> None:
    grid = np.ones((5, 5), dtype=bool)
    field = distances(grid, (10, -3), (12, -1, 0), blocked={(12, 0)})
    assert field.cost(12, 0, 0) == -1  # blocked
    assert field.cost(12, 1, 0) == 8  # around it: R M L M M L M R
    assert field.cost(99, 99, 0) == -1
    with pytest.raises(ValueError, match='not reachable'):
        field.actions_to(12, 0, 0)
    assert field.actions_to(12, -1, 0) == []
    assert field.actions_to(12, -1, 180) in (['RotateLeft', 'RotateLeft'],
                                             ['RotateRight', 'RotateRight'])


def test_horizon_actions() -> None:
    assert horizon_actions(30, 60) == ['LookDown', 'LookDown']
    assert horizon_actions(30, -30) == ['LookUp'] * 4
    assert horizon_actions(15, 15) == []


def test_vectorised_frustum_matches_the_scalar_test() -> None:
    rng = np.random.default_rng(3)
    from amslam_sim.world.geometry import Box

    for _ in range(20):
        lo = rng.uniform(-1, 3, 3)
        lo[2] = rng.uniform(0, 1.5)
        hi = lo + rng.uniform(0.02, 0.8, 3)
        obj = SceneObject('x', 'Apple', shape=[Box(tuple(lo), tuple(hi))])
        ij = rng.integers(-4, 12, size=(30, 2))
        x, y = ij[:, 0] * 0.25, ij[:, 1] * 0.25
        for r in (0, 90, 180, 270):
            vec = _frustum_mask(lo, hi, x, y, r, 1.5, 1.5)
            for k in range(len(ij)):
                for h_idx, h in enumerate(HORIZONS):
                    assert vec[k, h_idx] == in_frustum(obj, int(ij[k, 0]), int(ij[k, 1]), r, h,
                                                       1.5, 1.5)


@pytest.fixture(scope='module')
def episodes() -> list:
    return [benchmark.episode('valid_unseen', i, 0) for i in range(6)]


def _state(sim: Simulator) -> tuple:
    s = sim.state
    return (s.x, s.y, s.rotation_deg, s.horizon_deg, s.held_object, s.step_count,
            s.failure_count, sim.scene.version)


def test_oracle_navigation_reaches_a_pose_where_the_next_subgoal_starts(episodes) -> None:
    for ep in episodes:
        sim = Simulator()
        sim.reset_scene(ep.scene)
        goto = next(sg.index for sg in ep.task.subgoals if sg.type == 'GotoLocation')
        before = _state(sim)
        nav = navigation_to_subgoal(sim, ep.task, goto)
        assert _state(sim) == before, 'the oracle must not change the simulator'
        assert nav.success, nav.message
        assert nav.goal == nav.unperturbed_goal
        for action in nav.actions:
            assert sim.step(action).success
        s = sim.state
        assert (round(s.x / 0.25), round(s.y / 0.25), s.rotation_deg, s.horizon_deg) == (
            nav.goal.i, nav.goal.j, nav.goal.rotation_deg, nav.goal.horizon_deg)
        result = sim.step(nav.action, sim.object_mask(nav.object_id))
        assert result.success, result.message
        planned = ep.task.subgoals[goto].object_ids
        assert nav.object_id in planned or ep.task.subgoals[goto + 1].target


def test_oracle_navigation_from_the_middle_of_a_task(episodes) -> None:
    ep = next(e for e in episodes if sum(sg.type == 'GotoLocation'
                                         for sg in e.task.subgoals) >= 2)
    sim = Simulator()
    sim.reset_scene(ep.scene)
    second = [sg.index for sg in ep.task.subgoals if sg.type == 'GotoLocation'][1]
    for act in ep.task.expert_actions:
        if act.subgoal_index >= second:
            break
        mask = None if not act.object_id else sim.object_mask(act.object_id)
        assert sim.step(act.action, mask).success
    nav = navigation_to_subgoal(sim, ep.task, second)
    assert nav.success, nav.message
    for action in nav.actions:
        assert sim.step(action).success
    assert sim.step(nav.action, sim.object_mask(nav.object_id)).success


def test_perturbations_are_seeded_and_bounded(episodes) -> None:
    ep = episodes[0]
    sim = Simulator()
    sim.reset_scene(ep.scene)
    goto = next(sg.index for sg in ep.task.subgoals if sg.type == 'GotoLocation')
    base = navigation_to_subgoal(sim, ep.task, goto)
    field = distance_field(sim)
    moved = set()
    for seed in range(8):
        nav = navigation_to_subgoal(sim, ep.task, goto, displacement_cells=1, seed=seed)
        again = navigation_to_subgoal(sim, ep.task, goto, displacement_cells=1, seed=seed)
        assert nav == again
        g, u = nav.goal, nav.unperturbed_goal
        assert u == base.goal
        assert max(abs(g.i - u.i), abs(g.j - u.j)) == 1 and g.horizon_deg == u.horizon_deg
        assert field.cost(g.i, g.j, g.rotation_deg) >= 0
        moved.add((g.i, g.j))
        hor = navigation_to_subgoal(sim, ep.task, goto, random_horizon=True, seed=seed)
        assert (hor.goal.i, hor.goal.j) == (u.i, u.j) and hor.goal.horizon_deg in HORIZONS
        looks = [a for a in hor.actions if a in ('LookUp', 'LookDown')]
        assert len(looks) == abs(hor.goal.horizon_deg - sim.state.horizon_deg) // 15
    assert len(moved) > 1, 'different seeds should move the goal differently'
    horizons = {navigation_to_subgoal(sim, ep.task, goto, random_horizon=True,
                                      seed=s).goal.horizon_deg for s in range(12)}
    assert len(horizons) > 2


def test_oracle_rejects_bad_subgoal_indices(episodes) -> None:
    ep = episodes[0]
    sim = Simulator()
    sim.reset_scene(ep.scene)
    assert not navigation_to_subgoal(sim, ep.task, 99).success
    pickup = next(sg.index for sg in ep.task.subgoals if sg.type != 'GotoLocation')
    nav = navigation_to_subgoal(sim, ep.task, pickup)
    assert not nav.success and 'not GotoLocation' in nav.message


def test_subgoal_source_and_first_primitives(episodes) -> None:
    for ep in episodes:
        subgoals = subgoal_source(ep.task)
        assert subgoals == list(ep.task.subgoals)
        sim = Simulator()
        sim.reset_scene(ep.scene)
        nxt = subgoals[1]
        prims = first_primitive(sim, nxt)
        assert prims and prims[0][1] == subgoals[0].object_ids[0]
