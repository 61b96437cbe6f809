"""Choosing the camera horizon on arrival at a waypoint (the online planner's step 3).

The agent sweeps the 6 horizons ``{60, 45, 30, 15, 0, -15}`` (deg, positive down), scores each by
the largest mask of the target class with confidence ``> 0.8``, and settles on the best one
``h*``. If the following interaction fails, it retries at ``h*``, ``h* + 15``, ``h* - 15``
(clipped to [-30, 60]). The ablation "+ rand. horizon" replaces all of this by a uniform draw
from ``{60, 45, ..., -30}``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from amslam_common.vocabulary import map_type
from amslam_mapping.observations import Detection

HORIZON_MIN = -30
HORIZON_MAX = 60
HORIZON_STEP = 15
SEARCH_HORIZONS: tuple[int, ...] = (60, 45, 30, 15, 0, -15)
"""The horizons visited by the search, in the paper's order (also the tie-break preference)."""
ALL_HORIZONS: tuple[int, ...] = (60, 45, 30, 15, 0, -15, -30)
"""Every horizon the agent can take; the random-horizon variant draws from these."""
MASK_CONFIDENCE = 0.8
"""A mask counts when its confidence is strictly above this (paper: > 0.8)."""
DEFAULT_HORIZON = 30
"""Horizon used when the target is never detected during the sweep (ALFRED's start horizon)."""


def check_horizon(h: int) -> int:
    """``h`` if it is a valid horizon (a multiple of 15 in [-30, 60]), else ValueError."""
    if h % HORIZON_STEP or not HORIZON_MIN <= h <= HORIZON_MAX:
        raise ValueError(f'horizon must be a multiple of 15 in [-30, 60], got {h}')
    return int(h)


def clip_horizon(h: int) -> int:
    """``h`` clipped to [-30, 60]."""
    return max(HORIZON_MIN, min(HORIZON_MAX, int(h)))


def horizon_actions(current: int, target: int) -> list[str]:
    """LookDown (positive) / LookUp steps of 15 deg from ``current`` to ``target``."""
    check_horizon(current)
    check_horizon(target)
    n = (target - current) // HORIZON_STEP
    return ['LookDown'] * n if n >= 0 else ['LookUp'] * (-n)


def sweep_order(current: int, horizons: Sequence[int] = SEARCH_HORIZONS) -> list[int]:
    """Order to visit ``horizons`` from ``current``: start at the nearer end, then sweep across.

    (The order does not change the result; it only minimizes the LookUp/LookDown count.)
    """
    lo, hi = min(horizons), max(horizons)
    down_first = abs(hi - current) <= abs(current - lo)
    return sorted(horizons, reverse=down_first)


def sweep_actions(current: int, horizons: Sequence[int] = SEARCH_HORIZONS
                  ) -> list[tuple[list[str], int]]:
    """``[(actions, horizon reached)]`` that visit every search horizon from ``current``."""
    out = []
    h = check_horizon(current)
    for target in sweep_order(current, horizons):
        out.append((horizon_actions(h, target), target))
        h = target
    return out


def matches_target(object_type: str, target_type: str) -> bool:
    """True when a detection of ``object_type`` counts for ``target_type`` (map aliases too)."""
    return object_type == target_type or map_type(object_type) == map_type(target_type)


def mask_score(detections: Iterable[Detection], target_type: str,
               min_confidence: float = MASK_CONFIDENCE) -> int:
    """Largest mask area (px) among detections of ``target_type`` with confidence > threshold."""
    areas = [d.area for d in detections
             if matches_target(d.object_type, target_type) and d.confidence > min_confidence]
    return max(areas, default=0)


def best_horizon(scores: dict[int, int], preference: Sequence[int] = SEARCH_HORIZONS
                 ) -> int | None:
    """Horizon with the largest score (> 0); ties go to the earlier one in ``preference``."""
    ranked = [h for h in preference if scores.get(h, 0) > 0]
    if not ranked:
        return None
    return max(ranked, key=lambda h: (scores[h], -preference.index(h)))


def backtrack_horizons(h_star: int) -> list[int]:
    """Retry order after a failed interaction: ``h*, h*+15, h*-15`` clipped, duplicates dropped."""
    out: list[int] = []
    for h in (h_star, h_star + HORIZON_STEP, h_star - HORIZON_STEP):
        h = clip_horizon(h)
        if h not in out:
            out.append(h)
    return out


def random_horizon(rng: np.random.Generator) -> int:
    """The "+ rand. horizon" ablation: a uniform draw from {60, 45, ..., -30} (seeded ``rng``)."""
    return int(ALL_HORIZONS[int(rng.integers(len(ALL_HORIZONS)))])


class HorizonSearch:
    """Step-by-step horizon search for one navigation subgoal.

    Usage at a waypoint (the node executes each action and reports what it sees)::

        search = HorizonSearch('Apple', start_horizon=h_now, fallback_types=('Fridge',))
        search.observe(detector.detect(frame))          # at the current horizon
        while (action := search.next_action()) is not None:
            execute(action)                             # LookUp / LookDown
            search.observe(detector.detect(frame))
        # now at search.best_horizon; on an interaction failure:
        for h in search.backtrack_order(): ...           # search.actions_to(h)

    Args:
        target_type: class whose mask is scored.
        start_horizon: the agent's horizon when the search starts, deg.
        fallback_types: classes scored instead when the target is never detected (e.g. its
            container), in order.
        default_horizon: used when nothing is detected at all.
    """

    def __init__(self, target_type: str, start_horizon: int,
                 fallback_types: Sequence[str] = (), horizons: Sequence[int] = SEARCH_HORIZONS,
                 min_confidence: float = MASK_CONFIDENCE,
                 default_horizon: int = DEFAULT_HORIZON) -> None:
        self.types = (target_type, *fallback_types)
        self.horizons = tuple(horizons)
        self.min_confidence = min_confidence
        self.default_horizon = check_horizon(default_horizon)
        self.horizon = check_horizon(start_horizon)
        self.scores: dict[str, dict[int, int]] = {t: {} for t in self.types}
        self._queue = [a for actions, _ in sweep_actions(self.horizon, self.horizons)
                       for a in actions]
        self._swept = False
        self.scored_type: str | None = None

    def observe(self, detections: Iterable[Detection]) -> None:
        """Score the detections of the frame at the current horizon (ignored off the set)."""
        if self.horizon not in self.horizons or self._swept:
            return
        dets = list(detections)
        for t in self.types:
            self.scores[t][self.horizon] = mask_score(dets, t, self.min_confidence)

    def next_action(self) -> str | None:
        """Next LookUp/LookDown (sweep, then go to h*); None once at h*. Assumes success."""
        if self._queue:
            action = self._queue.pop(0)
        elif not self._swept:
            self._swept = True
            self._queue = horizon_actions(self.horizon, self.best_horizon)
            if not self._queue:
                return None
            action = self._queue.pop(0)
        else:
            return None
        self.horizon += HORIZON_STEP if action == 'LookDown' else -HORIZON_STEP
        return action

    @property
    def done(self) -> bool:
        """True once the sweep is over and the agent is at h*."""
        return self._swept and not self._queue

    @property
    def best_horizon(self) -> int:
        """h*: best-scoring horizon of the first class detected (else ``default_horizon``).

        ``scored_type`` tells which class decided it (None: nothing detected).
        """
        for t in self.types:
            h = best_horizon(self.scores[t], self.horizons)
            if h is not None:
                self.scored_type = t
                return h
        self.scored_type = None
        return self.default_horizon

    def backtrack_order(self) -> list[int]:
        """Horizons to try the interaction at: h*, h*+15, h*-15 (clipped, no duplicates)."""
        return backtrack_horizons(self.best_horizon)

    def actions_to(self, target: int) -> list[str]:
        """Actions from the current horizon to ``target``; updates the tracked horizon."""
        actions = horizon_actions(self.horizon, target)
        self.horizon = target
        return actions
