"""``policy: semantic-search``: go where the current target is likely (beyond the paper).

FILM's idea, with a prior counted from ALFRED's train scenes instead of a learned CNN
(:mod:`amslam_learning.exploration.location_prior`; no language model): for the target ``t`` of
the navigation subgoal (the target object parser's reading of its instructions), ``w(t, R)`` is
the expected number of ``t`` per instance of large type ``R`` (an apple: counter tops, dining
tables, fridges, ...; a large target: the large types it stands near).

Per policy step:

1. **Done?** The subgoal ends (Stop) as soon as the target is where the planner will find it
   and can act on it: a large target on the semantic map (confidence >= 0.5), a small one
   sighted by the small-object store *from close by*; or, when the parser names a closed
   container (fridge, cabinet, drawer, microwave, safe: the execution opens it), that container.
   A sighting from afar is not enough (the planner sends the agent to the sighting pose, and an
   interaction reaches 1.5 m): the agent first walks along that line of sight up to what blocks
   it (:func:`approach_goal`), so that the store keeps a nearer, larger view. Also after
   ``max_steps`` policy steps in the subgoal, or when no frontier is left.
2. **Where next?** Frontier cells: reachable free cells (post-processed navigable and visited)
   next to cells that neither the map nor the agent's own view cones have seen. Each gets
   ``unseen(f) * (1 + gain * sum_R w(t, R) [an R cell within 3 cells of f])``: new ground,
   more so where furniture that holds the target continues into the unknown. The goal maximises
   that value over ``1 + cost / cost_scale`` (path cost by Dijkstra, failed moves avoided).
3. **Go**: the first action of the plan, re-planned every step.

The phase starts with 4 RotateRight (a look around; the augmentation's zigzag adds the horizons)
unless the first target is already in sight.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.map_frame import MapPose, forward_vector, right_vector
from amslam_common.objects import kind
from amslam_common.vocabulary import (
    LARGE_TYPES,
    MAP_CHANNELS,
    NAVIGABLE_CHANNEL,
    is_large,
    map_type,
)
from amslam_planning.dijkstra import cost_to_go, plan_path
from amslam_planning.errors import NoPathError

from .policy import ExplorationObservation, ExplorationPolicy, ExplorationSubgoal, ExplorationTask

DEFAULT_PRIOR = Path(__file__).resolve().parent / 'checkpoints' / 'location_prior.json'
DEFAULT_CLOSE_AREAS = DEFAULT_PRIOR.parent / 'close_areas.json'
MAP_CONFIDENCE = 0.5
APPROACH_CLOSE = 0
"""A sighting with something blocking within this many cells ahead counts as taken from close
by. 0: only one taken right in front of what blocks the line of sight (measured on
alfred_dev_unseen: with 3, most sightings the planner then used were 2-3 m from the object, out
of the 1.5 m an interaction reaches)."""
APPROACH_REACH = 10
VIEW_DEPTH = 3
"""Cells ahead that the agent's own view cone marks seen: a cell this close in view that the map
still shows nothing of is an obstacle or a wall, not unexplored ground (the map itself reaches
9 cells ahead, but only where it sees floor or furniture)."""


def _known_type(name: str) -> bool:
    try:
        kind(name)
    except (KeyError, ValueError):
        return False
    return True


def opens(container: str) -> bool:
    """True for a container the execution opens (its contents are hidden until then)."""
    return bool(container) and _known_type(container) and kind(container).openable


class LocationPrior:
    """``w(t, R)`` from the counts of :mod:`~amslam_learning.exploration.location_prior`."""

    def __init__(self, counts: dict[str, Any]) -> None:
        self.counts = counts
        self.on: dict[str, dict[str, int]] = counts.get('on', {})
        self.near: dict[str, dict[str, int]] = counts.get('near', {})
        self.instances: dict[str, int] = counts.get('instances', {})

    @classmethod
    def load(cls, path: str | Path | None = None) -> LocationPrior:
        p = Path(path) if path else DEFAULT_PRIOR
        return cls(json.loads(p.read_text()))

    def weights(self, target: str) -> dict[str, float]:
        """Large map type -> expected number of ``target`` per instance (or, for a large target,
        how often an instance of it stands near one of that type)."""
        t = map_type(target) if is_large(target) else target
        table = self.near.get(t, {}) if is_large(target) else self.on.get(t, {})
        return {r: n / (self.instances.get(r, 0) + 1.0) for r, n in table.items()
                if r in LARGE_TYPES}


def view_cone(pose: MapPose, size: int, depth: int = VIEW_DEPTH) -> np.ndarray:
    """``bool [G, G]``: cells of a 60-deg cone ``depth`` cells ahead of ``pose``."""
    out = np.zeros((size, size), dtype=bool)
    fr, fc = forward_vector(pose.rot)
    rr, rc = right_vector(pose.rot)
    for d in range(0, depth + 1):
        half = int(np.ceil(d * 0.58)) if d else 0
        for s in range(-half, half + 1):
            r, c = pose.row + d * fr + s * rr, pose.col + d * fc + s * rc
            if 0 <= r < size and 0 <= c < size:
                out[r, c] = True
    return out


def approach_goal(seen_from: MapPose, free: np.ndarray, passable: np.ndarray | None = None,
                  close: int = APPROACH_CLOSE, reach: int = APPROACH_REACH) -> MapPose | None:
    """Where to stand to see a sighted object from closer: along the line of sight from the
    sighting pose, up to what blocks it (what the object lies on or in), the farthest cell the
    agent can plan to (``free``), facing the same way. ``passable`` (default ``free``) says which
    cells do not block the line (e.g. the raw navigable channel, whose post-processing drops
    cells next to the agent). None when the line is blocked within ``close`` cells (seen from
    close by) or no cell along it can be planned to."""
    line = free if passable is None else (free | passable)
    fr, fc = forward_vector(seen_from.rot)
    blocked_at, goal = 0, 0
    while blocked_at < reach:
        r, c = seen_from.row + (blocked_at + 1) * fr, seen_from.col + (blocked_at + 1) * fc
        if not (0 <= r < free.shape[0] and 0 <= c < free.shape[1]) or not line[r, c]:
            break
        blocked_at += 1
        if free[r, c]:
            goal = blocked_at
    if blocked_at <= close or goal == 0:
        return None
    return MapPose(seen_from.row + goal * fr, seen_from.col + goal * fc, seen_from.rot)


def _near(mask: np.ndarray, radius: int) -> np.ndarray:
    """``bool``: cells within ``radius`` (Chebyshev) of a True cell."""
    out = mask.copy()
    for _ in range(radius):
        grown = out.copy()
        grown[1:] |= out[:-1]
        grown[:-1] |= out[1:]
        grown[:, 1:] |= out[:, :-1]
        grown[:, :-1] |= out[:, 1:]
        grown[1:, 1:] |= out[:-1, :-1]
        grown[:-1, :-1] |= out[1:, 1:]
        grown[1:, :-1] |= out[:-1, 1:]
        grown[:-1, 1:] |= out[1:, :-1]
        out = grown
    return out


def _box_sum(values: np.ndarray, radius: int) -> np.ndarray:
    """Sum of ``values`` over the (2 radius + 1)^2 box around each cell (zero outside)."""
    p = np.pad(values, radius)
    c = p.cumsum(0).cumsum(1)
    c = np.pad(c, ((1, 0), (1, 0)))
    k = 2 * radius + 1
    return c[k:, k:] - c[:-k, k:] - c[k:, :-k] + c[:-k, :-k]


class SemanticSearchPolicy(ExplorationPolicy):
    """See the module docstring.

    Args:
        prior: the location prior.
        close_areas: per type (and ``'*'`` for any), the mask area of a close sighting.
        max_steps: policy steps per navigation subgoal before a forced Stop.
        gain: weight of the prior against plain new ground.
        cost_scale: path cost (actions) that halves a frontier's value.
        initial_rotations: RotateRight at the start of the phase.
    """

    uses_subgoals = True

    def __init__(self, prior: LocationPrior, max_steps: int = 40, gain: float = 4.0,
                 cost_scale: float = 8.0, initial_rotations: int = 4,
                 close_areas: dict[str, float] | None = None) -> None:
        self.prior = prior
        self.close_areas = close_areas or {}
        self.max_steps = max_steps
        self.gain = gain
        self.cost_scale = cost_scale
        self.initial_rotations = initial_rotations
        self.reset(ExplorationTask())

    # -- the interface ----------------------------------------------------------------------------
    def reset(self, task: ExplorationTask) -> None:
        self.task = task
        self.blocked: set[tuple[int, int, int]] = set()
        self.visited: set[tuple[int, int]] = set()
        self.seen: np.ndarray | None = None
        self.moves = 0
        self._spins_left = self.initial_rotations
        self._last: tuple[MapPose, str] | None = None
        self.goal: tuple[int, int] | None = None
        self.notes: list[str] = []
        self._approached: set[tuple[str, tuple[int, ...]]] = set()
        self._approaching: tuple[str, tuple[int, ...]] | None = None
        self.start_subgoal(0)

    def start_subgoal(self, index: int) -> None:
        self.index = index
        self.steps = 0
        self.goal = None

    def subgoal(self) -> ExplorationSubgoal:
        if self.index < len(self.task.subgoals):
            return self.task.subgoals[self.index]
        return ExplorationSubgoal(self.task.goal)

    def act(self, observation: ExplorationObservation) -> str:
        pose = self.observe(observation)
        action = self.decide(pose, observation)
        self.record(pose, action)
        return action

    def observe(self, observation: ExplorationObservation) -> MapPose:
        """Take in a step's observation (blocked moves, visited cells, view cones)."""
        pose = MapPose(*(int(v) for v in observation.map_pose))
        self._observe(pose, observation)
        return pose

    def record(self, pose: MapPose, action: str) -> None:
        """The action taken at ``pose`` (by this policy or another one driving)."""
        if action == 'MoveAhead':
            self.moves += 1
        self._last = (pose, action)
        if action != 'Stop':
            self.steps += 1

    # -- decisions ------------------------------------------------------------------------------
    def decide(self, pose: MapPose, obs: ExplorationObservation) -> str:
        sg = self.subgoal()
        free = self._free(obs)
        status, goal = self.status(sg, obs, pose, free)
        if status == 'found':
            self.notes.append(f'subgoal {self.index}: {sg.target or "?"} found')
            return 'Stop'
        if self._spins_left > 0:
            self._spins_left -= 1
            return 'RotateRight'
        if self.steps >= self.max_steps:
            self.notes.append(f'subgoal {self.index}: {self.max_steps} steps')
            return 'Stop'
        if obs.semantic is None:
            raise ValueError('SemanticSearchPolicy needs observation.semantic')
        if status == 'approach' and goal is not None and free is not None:
            action = self._approach(pose, free, goal)
            if action is not None:
                return action
        assert free is not None
        action = self._towards_frontier(pose, free, obs.semantic, sg.target)
        if action is None:
            self.notes.append(f'subgoal {self.index}: no frontier left')
            return 'Stop'
        return action

    def _free(self, obs: ExplorationObservation) -> np.ndarray | None:
        if obs.navigable is None:
            return None
        free = np.asarray(obs.navigable, dtype=bool).copy()
        h, w = free.shape
        for r, c in self.visited:
            if 0 <= r < h and 0 <= c < w:  # the agent can walk past the map's edge
                free[r, c] = True
        return free

    def found(self, sg: ExplorationSubgoal, obs: ExplorationObservation) -> bool:
        """The target (or the closed container it is in) is where the planner will find it."""
        pose = MapPose(*(int(v) for v in obs.map_pose))
        return self.status(sg, obs, pose, self._free(obs))[0] == 'found'

    def status(self, sg: ExplorationSubgoal, obs: ExplorationObservation, pose: MapPose,
               free: np.ndarray | None) -> tuple[str, MapPose | None]:
        """``('found', None)``: the target (or the closed container the parser puts it in) is
        where the planner will find it and can act on it: a large type on the map, a small one
        sighted with a mask as large as the experts see it from within reach
        (:meth:`close_area`); ``('approach', goal)``: sighted, smaller, ``goal`` is nearer along
        the line of sight; ``('search', None)``: not seen, or walked up to already."""
        by_type = {map_type(t): p for t, p in obs.sightings.items()}
        for t in obs.sighted:
            by_type.setdefault(map_type(t), (-1, -1, -1, 0))
        for name in (sg.target, sg.container if opens(sg.container) else ''):
            if not name:
                continue
            large = is_large(name)
            if large and obs.semantic is not None:
                ch = MAP_CHANNELS.index(map_type(name))
                if float(np.max(obs.semantic[ch])) >= MAP_CONFIDENCE:
                    return 'found', None
            sighting = by_type.get(map_type(name))
            if sighting is None:
                continue
            if sighting[0] < 0 or free is None:
                return 'found', None
            seen_from, area = MapPose(*sighting[:3]), sighting[3]
            if not large and area >= self.close_area(name):
                return 'found', None
            key = (name, tuple(seen_from))
            if key in self._approached:
                return 'search', None
            passable = (obs.semantic[NAVIGABLE_CHANNEL] > MAP_CONFIDENCE
                        if obs.semantic is not None else None)
            goal = approach_goal(seen_from, free, passable)
            if goal is None or (pose.row, pose.col) == (goal.row, goal.col):
                self._approached.add(key)  # walked up to it: look elsewhere for a closer view
                continue
            if self._approaching != key:
                self.notes.append(f'subgoal {self.index}: {name} seen from {tuple(seen_from)}, '
                                  f'walking up to {tuple(goal)}')
            self._approaching = key
            return 'approach', goal
        return 'search', None

    def close_area(self, object_type: str) -> float:
        """Mask area (pixels of the 300 x 300 camera) from which a sighting counts as close: the
        first quartile of the type's masks at the experts' interactions (else of all types)."""
        return self.close_areas.get(object_type, self.close_areas.get('*', 0.0))

    def _approach(self, pose: MapPose, free: np.ndarray, goal: MapPose) -> str | None:
        try:
            actions = plan_path(free, pose, (goal.row, goal.col, goal.rot), self.blocked)
        except NoPathError:
            actions = []
        if len(actions) <= 1 and self._approaching is not None:
            self._approached.add(self._approaching)  # there (or no way): done after this
        return actions[0] if actions else None

    def frontier_values(self, free: np.ndarray, semantic: np.ndarray, target: str
                        ) -> np.ndarray:
        """``float [G, G]``: the value of standing at each free cell (0: not a frontier)."""
        assert self.seen is not None
        observed = (semantic.max(axis=0) > 0) | self.seen
        unseen = ~observed
        frontier = free & _near(unseen, 1)
        gain = np.zeros(free.shape, dtype=np.float64)
        for r, w in self.prior.weights(target).items() if target else ():
            cells = semantic[MAP_CHANNELS.index(r)] >= MAP_CONFIDENCE
            if cells.any():
                gain += w * _near(cells, 3)
        new_ground = _box_sum(unseen.astype(np.float64), 2)
        return np.where(frontier, new_ground * (1.0 + self.gain * gain), 0.0)

    def _towards_frontier(self, pose: MapPose, free: np.ndarray, semantic: np.ndarray,
                          target: str) -> str | None:
        values = self.frontier_values(free, semantic, target)
        values[pose.row, pose.col] = 0.0
        cost = cost_to_go(free, pose, self.blocked).min(axis=0)
        score = np.where(np.isfinite(cost) & (values > 0),
                         values / (1.0 + np.where(np.isfinite(cost), cost, 0) / self.cost_scale),
                         0.0)
        for _ in range(5):
            if score.max() <= 0:
                return None
            r, c = np.unravel_index(int(np.argmax(score)), score.shape)
            self.goal = (int(r), int(c))
            try:
                actions = plan_path(free, pose, (int(r), int(c), None), self.blocked)
            except NoPathError:
                actions = []
            if actions:
                return actions[0]
            score[r, c] = 0.0
        return None

    # -- what the policy keeps ------------------------------------------------------------------
    def _observe(self, pose: MapPose, obs: ExplorationObservation) -> None:
        size = obs.navigable.shape[0] if obs.navigable is not None else 37
        if self.seen is None:
            self.seen = np.zeros((size, size), dtype=bool)
        if self._last is not None:
            last_pose, last_action = self._last
            if last_action == 'MoveAhead' and tuple(last_pose[:2]) == tuple(pose[:2]):
                self.blocked.add((last_pose.row, last_pose.col, last_pose.rot))
        self.visited.add((pose.row, pose.col))
        spun = self._last is not None and self._last[1] == 'MoveAhead' and self.moves % 2 == 0
        rotations = (0, 90, 180, 270) if spun or self._last is None else (pose.rot,)
        for rot in rotations:
            self.seen |= view_cone(MapPose(pose.row, pose.col, rot), size)


def load_close_areas(path: str | Path | None = None) -> dict[str, float]:
    """``type -> first quartile`` of :mod:`~amslam_learning.exploration.close_areas`'s table,
    ``'*'`` the median over the types."""
    p = Path(path) if path else DEFAULT_CLOSE_AREAS
    if not p.exists():
        return {}
    types = json.loads(p.read_text())['types']
    out = {t: float(v['p25']) for t, v in types.items()}
    if out:
        out['*'] = float(np.median(list(out.values())))
    return out


@lru_cache(maxsize=2)
def _load(path: str) -> tuple[LocationPrior, dict[str, float]]:
    prior = LocationPrior.load(path or None)
    areas = Path(path).parent / DEFAULT_CLOSE_AREAS.name if path else DEFAULT_CLOSE_AREAS
    return prior, load_close_areas(areas)


def from_parameters(settings: Any) -> ExplorationPolicy:
    """The registered ``semantic-search`` policy from exploration_node's parameters (the
    close-mask table is read from beside the prior)."""
    prior, areas = _load(str(settings.location_prior))
    return SemanticSearchPolicy(prior, int(settings.max_subgoal_steps), close_areas=areas)
