"""Dijkstra over (row, col, rot): optimal against brute force and an independent BFS."""

import itertools
from collections import deque

import numpy as np
import pytest

from amslam_planning.dijkstra import cost_to_go, plan_path, plan_to_any, reachable_cells
from amslam_planning.errors import NoPathError

FWD = {0: (-1, 0), 90: (0, 1), 180: (1, 0), 270: (0, -1)}


def simulate(free, start, actions, blocked=()):
    """Execute actions; assert every MoveAhead is legal. Returns the final state."""
    r, c, rot = start
    for a in actions:
        if a == 'MoveAhead':
            assert (r, c, rot) not in blocked
            dr, dc = FWD[rot]
            r, c = r + dr, c + dc
            assert 0 <= r < free.shape[0] and 0 <= c < free.shape[1] and free[r, c], (r, c)
        elif a == 'RotateLeft':
            rot = (rot - 90) % 360
        elif a == 'RotateRight':
            rot = (rot + 90) % 360
        else:
            raise AssertionError(a)
    return r, c, rot


def bfs_reference(free, start):
    """Independent BFS: state -> number of actions (encoded with a direction index)."""
    dirs = [(-1, 0), (0, 1), (1, 0), (0, -1)]
    s = (start[0], start[1], start[2] // 90)
    dist = {s: 0}
    q = deque([s])
    while q:
        r, c, k = q.popleft()
        nbrs = [(r, c, (k + 1) % 4), (r, c, (k + 3) % 4)]
        rr, cc = r + dirs[k][0], c + dirs[k][1]
        if 0 <= rr < free.shape[0] and 0 <= cc < free.shape[1] and free[rr, cc]:
            nbrs.append((rr, cc, k))
        for n in nbrs:
            if n not in dist:
                dist[n] = dist[(r, c, k)] + 1
                q.append(n)
    return {(r, c, k * 90): d for (r, c, k), d in dist.items()}


def brute_force_length(free, start, goal, max_len):
    """Shortest sequence length by enumerating every action sequence up to max_len."""
    for n in range(max_len + 1):
        for seq in itertools.product(('MoveAhead', 'RotateLeft', 'RotateRight'), repeat=n):
            try:
                end = simulate(free, start, seq)
            except AssertionError:
                continue
            if end == goal:
                return n
    return None


def test_straight_and_turn():
    free = np.ones((37, 37), dtype=bool)
    assert plan_path(free, (18, 18, 0), (16, 18, 0)) == ['MoveAhead', 'MoveAhead']
    assert plan_path(free, (18, 18, 0), (18, 20, 90)) == ['RotateRight', 'MoveAhead', 'MoveAhead']
    assert plan_path(free, (18, 18, 0), (18, 18, 180)) in (['RotateRight'] * 2, ['RotateLeft'] * 2)
    assert plan_path(free, (18, 18, 0), (18, 18, 0)) == []
    back = plan_path(free, (18, 18, 0), (20, 18, None))
    assert len(back) == 4 and simulate(free, (18, 18, 0), back)[:2] == (20, 18)


def test_brute_force_on_small_grids():
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(6):
        free = rng.random((4, 4)) > 0.3
        cells = list(zip(*np.nonzero(free), strict=True))
        start = (*cells[0], int(rng.choice([0, 90, 180, 270])))
        for goal_cell in cells[1:5]:
            goal = (int(goal_cell[0]), int(goal_cell[1]), int(rng.choice([0, 90, 180, 270])))
            ref = brute_force_length(free, start, goal, 6)
            try:
                actions = plan_path(free, start, goal)
            except NoPathError:
                assert ref is None or ref > 6 or bfs_reference(free, start).get(goal) is None
                continue
            assert simulate(free, start, actions) == goal
            if ref is not None:
                assert len(actions) == ref
                checked += 1
            else:
                assert len(actions) > 6
    assert checked >= 8


@pytest.mark.parametrize('seed', range(5))
def test_optimal_against_bfs_on_random_grids(seed):
    rng = np.random.default_rng(100 + seed)
    free = rng.random((12, 12)) > 0.35
    start = (6, 6, 90)
    free[6, 6] = False  # the start cell need not be free
    ref = bfs_reference(free, start)
    ctg = cost_to_go(free, start)
    for (r, c, rot), d in ref.items():
        assert ctg[rot // 90, r, c] == d
    assert np.isfinite(ctg).sum() == len(ref)
    goals = rng.choice(len(ref), size=min(15, len(ref)), replace=False)
    states = list(ref)
    for g in goals:
        goal = states[int(g)]
        actions = plan_path(free, start, goal)
        assert len(actions) == ref[goal]
        assert simulate(free, start, actions) == goal
    # Unreachable free cells raise.
    reach = reachable_cells(free, start)
    for r, c in zip(*np.nonzero(free & ~reach), strict=True):
        with pytest.raises(NoPathError):
            plan_path(free, start, (int(r), int(c), None))


def test_no_path_and_blocked_moves():
    free = np.ones((5, 5), dtype=bool)
    free[:, 2] = False  # a wall
    with pytest.raises(NoPathError, match='no path'):
        plan_path(free, (2, 0, 90), (2, 4, None))
    free[4, 2] = True  # a gap at the bottom
    actions = plan_path(free, (2, 0, 90), (2, 4, 90))
    assert simulate(free, (2, 0, 90), actions) == (2, 4, 90)
    assert ('MoveAhead' in actions) and len(actions) == 12
    # Knowing that moving right from (4, 1) into the gap fails leaves no way through.
    with pytest.raises(NoPathError):
        plan_path(free, (2, 0, 90), (2, 4, 90), blocked={(4, 1, 90)})
    # Blocking the first move of the best route forces the next best (one more turn).
    open_grid = np.ones((3, 3), dtype=bool)
    a = plan_path(open_grid, (2, 0, 0), (0, 2, None), blocked={(2, 0, 0)})
    assert simulate(open_grid, (2, 0, 0), a, {(2, 0, 0)})[:2] == (0, 2)
    assert a[0] != 'MoveAhead' and len(a) == 6  # vs 5 unblocked
    assert len(plan_path(open_grid, (2, 0, 0), (0, 2, None))) == 5


def test_plan_to_any_picks_nearest_goal():
    free = np.ones((9, 9), dtype=bool)
    actions, reached = plan_to_any(free, (4, 4, 0), [(0, 4, None), (4, 6, 90), (8, 8, None)])
    assert reached == (4, 6, 90) and len(actions) == 3
    with pytest.raises(NoPathError):
        plan_to_any(free, (4, 4, 0), [])
