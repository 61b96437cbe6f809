"""Dijkstra's algorithm over agent states ``(row, col, rot)`` on the navigable map.

Transitions: ``MoveAhead`` to the cell in front (cost ``move_cost``; only into a free, in-bounds
cell and not from a state in ``blocked``), ``RotateLeft`` / ``RotateRight`` (cost
``rotate_cost``). The start state is allowed even when its cell is not free (the agent stands
there). Ties between equal-cost paths are broken deterministically (expansion order MoveAhead,
RotateLeft, RotateRight, then insertion order).
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from amslam_common.map_frame import ROTATIONS, MapPose, forward_vector, normalize_rotation

from .errors import NoPathError

PLANNER_ACTIONS: tuple[str, ...] = ('MoveAhead', 'RotateLeft', 'RotateRight')

GoalSpec = tuple[int, int, int | None]
"""A goal ``(row, col, rot)``; ``rot`` None accepts any rotation at that cell."""


@dataclass(frozen=True)
class PathCosts:
    """Edge costs (the paper's planner: all 1)."""

    move_cost: float = 1.0
    rotate_cost: float = 1.0


def _successors(state: MapPose, free: np.ndarray, blocked: Collection[tuple[int, int, int]],
                costs: PathCosts) -> Iterable[tuple[str, MapPose, float]]:
    row, col, rot = state
    fr, fc = forward_vector(rot)
    r2, c2 = row + fr, col + fc
    if (0 <= r2 < free.shape[0] and 0 <= c2 < free.shape[1] and free[r2, c2]
            and (row, col, rot) not in blocked):
        yield 'MoveAhead', MapPose(r2, c2, rot), costs.move_cost
    yield 'RotateLeft', MapPose(row, col, (rot - 90) % 360), costs.rotate_cost
    yield 'RotateRight', MapPose(row, col, (rot + 90) % 360), costs.rotate_cost


def _search(free: np.ndarray, start: Sequence[int],
            is_goal: Callable[[MapPose], bool] | None,
            blocked: Collection[tuple[int, int, int]], costs: PathCosts
            ) -> tuple[dict[MapPose, float], dict[MapPose, tuple[MapPose, str]], MapPose | None]:
    """Dijkstra from ``start``; stops at the first goal popped (None: explore everything)."""
    free = np.asarray(free, dtype=bool)
    s = MapPose(int(start[0]), int(start[1]), normalize_rotation(start[2]))
    dist: dict[MapPose, float] = {s: 0.0}
    parent: dict[MapPose, tuple[MapPose, str]] = {}
    counter = itertools.count()
    heap: list[tuple[float, int, MapPose]] = [(0.0, next(counter), s)]
    done: set[MapPose] = set()
    while heap:
        d, _, state = heapq.heappop(heap)
        if state in done:
            continue
        done.add(state)
        if is_goal is not None and is_goal(state):
            return dist, parent, state
        for action, nxt, cost in _successors(state, free, blocked, costs):
            nd = d + cost
            if nd < dist.get(nxt, float('inf')):
                dist[nxt] = nd
                parent[nxt] = (state, action)
                heapq.heappush(heap, (nd, next(counter), nxt))
    return dist, parent, None


def _actions_to(parent: dict[MapPose, tuple[MapPose, str]], goal: MapPose) -> list[str]:
    actions: list[str] = []
    state = goal
    while state in parent:
        state, action = parent[state]
        actions.append(action)
    return actions[::-1]


def plan_to_any(free: np.ndarray, start: Sequence[int], goals: Iterable[GoalSpec],
                blocked: Collection[tuple[int, int, int]] = (),
                costs: PathCosts = PathCosts()) -> tuple[list[str], MapPose]:
    """Cheapest action list from ``start`` to the nearest of ``goals``, and the state reached.

    Args:
        free: ``bool [H, W]`` cells the agent may move into (the navigable map).
        start: ``(row, col, rot)``.
        goals: ``(row, col, rot or None)`` targets.
        blocked: states from which MoveAhead is known to fail (e.g. after a failed action).

    Raises:
        NoPathError: when no goal is reachable.
    """
    goal_list = list(goals)
    exact = {(r, c, normalize_rotation(rot)) for r, c, rot in goal_list if rot is not None}
    any_rot = {(r, c) for r, c, rot in goal_list if rot is None}
    if not goal_list:
        raise NoPathError('no goal given')

    def is_goal(s: MapPose) -> bool:
        return (s.row, s.col) in any_rot or tuple(s) in exact

    _, parent, reached = _search(free, start, is_goal, blocked, costs)
    if reached is None:
        shown = ', '.join(str(g) for g in goal_list[:4]) + (' ...' if len(goal_list) > 4 else '')
        raise NoPathError(f'no path from {tuple(start)} to {shown} over the navigable map')
    return _actions_to(parent, reached), reached


def plan_path(free: np.ndarray, start: Sequence[int], goal: GoalSpec,
              blocked: Collection[tuple[int, int, int]] = (),
              costs: PathCosts = PathCosts()) -> list[str]:
    """Cheapest action list from ``start`` to ``goal`` (``rot`` None: any rotation).

    Raises :class:`NoPathError` when the goal is unreachable.
    """
    return plan_to_any(free, start, [goal], blocked, costs)[0]


def cost_to_go(free: np.ndarray, start: Sequence[int],
               blocked: Collection[tuple[int, int, int]] = (),
               costs: PathCosts = PathCosts()) -> np.ndarray:
    """Path cost from ``start`` to every state, ``float [4, H, W]`` indexed by rotation / 90.

    Unreachable states are ``inf``.
    """
    free = np.asarray(free, dtype=bool)
    dist, _, _ = _search(free, start, None, blocked, costs)
    out = np.full((len(ROTATIONS), *free.shape), np.inf)
    for (r, c, rot), d in dist.items():
        out[rot // 90, r, c] = d
    return out


def reachable_cells(free: np.ndarray, start: Sequence[int],
                    blocked: Collection[tuple[int, int, int]] = ()) -> np.ndarray:
    """``bool [H, W]``: cells the agent can reach from ``start`` (its own cell included)."""
    return np.isfinite(cost_to_go(free, start, blocked)).any(axis=0)
