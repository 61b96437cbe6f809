"""The online planner for a navigation subgoal: waypoint -> Dijkstra actions (-> horizon search).

Free cells for planning are the post-processed navigable map, plus cells the agent has stood on
(``visited``; it was physically there) and the goal cell itself (a sighting pose may have been
filtered out by the post-processing). The start cell is always allowed.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable
from dataclasses import dataclass

import numpy as np

from amslam_common.map_frame import MapPose

from .dijkstra import plan_path, reachable_cells
from .errors import NoPathError
from .waypoints import Waypoint, WaypointGenerator


def free_cells(navigable: np.ndarray, visited: Iterable[tuple[int, int]] = (),
               extra: Iterable[tuple[int, int]] = ()) -> np.ndarray:
    """``bool [G, G]``: navigable or visited or extra cells (out-of-bounds entries ignored)."""
    free = np.array(navigable, dtype=bool, copy=True)
    for r, c in (*visited, *extra):
        if 0 <= r < free.shape[0] and 0 <= c < free.shape[1]:
            free[r, c] = True
    return free


def start_boxed_in(free: np.ndarray, start: MapPose | tuple[int, int, int],
                   blocked: Collection[tuple[int, int, int]] = ()) -> bool:
    """True when the agent at ``start`` can reach no other cell (every way out is blocked).

    The planner answers START_BLOCKED then rather than NO_PATH: the start, not the goal, is the
    problem (for example a start pose the map believes is inside furniture).
    """
    free = np.asarray(free, dtype=bool)
    start = MapPose(*(int(v) for v in start))
    if not (0 <= start.row < free.shape[0] and 0 <= start.col < free.shape[1]):
        return True
    return int(reachable_cells(free, start, blocked).sum()) <= 1


@dataclass(frozen=True)
class NavigationPlan:
    """A waypoint and the actions that reach it (``actions`` excludes the horizon search)."""

    waypoint: Waypoint
    actions: list[str]


class OnlinePlanner:
    """Waypoint generation + Dijkstra for navigation subgoals.

    Args:
        generator: the waypoint generator (owns the semantic map and the observation store).
    """

    def __init__(self, generator: WaypointGenerator) -> None:
        self.generator = generator

    def plan(self, target: str, container: str | None, agent_pose: MapPose | tuple[int, int, int],
             visited: Iterable[tuple[int, int]] = (),
             blocked: Collection[tuple[int, int, int]] = ()) -> NavigationPlan:
        """Plan to the waypoint of ``target`` (container fallback) from ``agent_pose``.

        ``blocked``: ``(row, col, rot)`` states whose MoveAhead failed; the path avoids them.
        Raises UnknownClassError / NotObservedError / NoPathError (see
        :meth:`WaypointGenerator.waypoint`).
        """
        pose = MapPose(*(int(v) for v in agent_pose))
        free = free_cells(self.generator.semantic_map.navigable(), visited)
        wp = self.generator.waypoint(target, container, pose, navigable=free, blocked=blocked)
        goal_free = free_cells(free, extra=[(wp.row, wp.col)])
        try:
            actions = plan_path(goal_free, pose, (wp.row, wp.col, wp.rot), blocked)
        except NoPathError as exc:
            raise NoPathError(f'{wp.target}: waypoint {tuple(wp.pose)} unreachable from '
                              f'{tuple(pose)} ({exc}); waypoint reason: {wp.reason}') from exc
        return NavigationPlan(wp, actions)
