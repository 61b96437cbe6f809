"""The per-episode wall-clock limit, and the result of an episode that did not finish.

Every service call of an episode waits at most for what is left of the episode's limit (and its
own cap). An episode that runs out of time, or loses a node, is recorded as a failure: SR 0, the
goal conditions met when it stopped (0 of 1 when the simulator could not say), and an ``error``
naming the kind (``timeout`` | ``node_died`` | ``worker_died`` | ``graph_error``), the reason,
the node and the last lines of its log.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

DEFAULT_EPISODE_LIMIT_S = 600.0
# The nodes' own waits inside an episode are safety nets. Their defaults (2 to 10 s) fire on a
# loaded host (a map 2 s late makes the planner answer MAP_TIMEOUT, which fails a navigation),
# and then the same episode does something else. Graphs that orchestrate.py starts wait long
# instead: the episode's wall-clock limit is what stops an episode that hangs.
PATIENT_WAITS: dict[str, dict[str, float]] = {
    'planner_node': {'map_wait_s': 60.0},
    'exploration_node': {'step_timeout_s': 60.0},
    'execution_node': {'service_timeout_s': 120.0, 'state_wait_s': 60.0, 'image_wait_s': 60.0},
}
ERROR_KINDS = ('timeout', 'node_died', 'worker_died', 'graph_error')


def patient(overrides: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """``overrides`` (node -> parameters) with PATIENT_WAITS added; a variant's own value of
    one of them wins."""
    merged = {node: dict(waits) for node, waits in PATIENT_WAITS.items()}
    for node, params in overrides.items():
        merged.setdefault(node, {}).update(params)
    return merged


def patient_variant(chosen: Any) -> Any:
    """The variant with :func:`patient` overrides (its ``parameters`` in the results say so)."""
    return dataclasses.replace(chosen, overrides=patient(chosen.overrides))


class EpisodeTimeoutError(TimeoutError):
    """The episode's wall-clock limit ran out (``phase``: where it was)."""

    def __init__(self, limit_s: float, phase: str, service: str = '') -> None:
        where = f' in {phase}' + (f' (waiting for {service})' if service else '')
        super().__init__(f'episode wall-clock limit of {limit_s:.0f} s reached{where}')
        self.limit_s = limit_s
        self.phase = phase
        self.service = service


class Deadline:
    """A wall-clock limit from now; ``clock`` is injectable for tests."""

    def __init__(self, limit_s: float, clock: Callable[[], float] = time.monotonic) -> None:
        if limit_s <= 0:
            raise ValueError(f'the episode limit must be positive, got {limit_s}')
        self.limit_s = limit_s
        self._clock = clock
        self._end = clock() + limit_s

    def remaining(self) -> float:
        return max(0.0, self._end - self._clock())

    def budget(self, cap_s: float, phase: str, service: str = '') -> float:
        """Seconds a call may wait: its own cap or what is left, whichever is less;
        EpisodeTimeoutError when nothing is left."""
        left = self.remaining()
        if left <= 0:
            raise EpisodeTimeoutError(self.limit_s, phase, service)
        return min(cap_s, left)

    def expired(self) -> bool:
        return self.remaining() <= 0


@dataclass(frozen=True)
class EpisodeError:
    """Why an episode has no regular result."""

    kind: str
    reason: str
    node: str = ''
    log_tail: str = ''

    def __post_init__(self) -> None:
        if self.kind not in ERROR_KINDS:
            raise ValueError(f"unknown error kind '{self.kind}' (known: {', '.join(ERROR_KINDS)})")

    def as_dict(self) -> dict[str, Any]:
        return {'kind': self.kind, 'reason': self.reason, 'node': self.node,
                'log': self.log_tail.splitlines()[-15:] if self.log_tail else []}


def failure_row(base: Mapping[str, Any], error: EpisodeError, wall_s: float,
                judged: Mapping[str, int] | None = None) -> dict[str, Any]:
    """The results row of an episode that did not finish.

    ``base``: what is known (split, index, seed, variant, parts, parameters, and the task's
    fields when the reset answered); ``judged``: the simulator's goal conditions, steps and
    failures when it could still say (else 0 of 1, 0 steps).
    """
    judged = dict(judged or {})
    total = max(1, int(judged.get('goal_conditions_total', 1)))
    row: dict[str, Any] = {
        'task_id': '', 'task_type': 'unknown', 'scene_id': '', 'goal': '',
        **dict(base),
        'success': False,
        'goal_conditions_met': min(int(judged.get('goal_conditions_met', 0)), total),
        'goal_conditions_total': total,
        'steps': int(judged.get('steps', 0)), 'failures': int(judged.get('failures', 0)),
        'expert_steps': max(1, int(base.get('expert_steps', 0) or judged.get('expert_steps', 1))),
        'exploration': {'ok': False, 'message': '', 'stop_reason': 'error', 'steps': 0,
                        'policy_steps': 0, 'failures': 0, 'coverage': 0,
                        'coverage_efficiency': 0.0},
        'execution': {'ok': False, 'message': error.reason, 'stop_reason': 'error',
                      'subgoals_total': 0, 'subgoals_completed': 0, 'log': []},
        'waypoints': [],
        'error': error.as_dict(),
        'wall_time_s': round(wall_s, 3),
    }
    return row
