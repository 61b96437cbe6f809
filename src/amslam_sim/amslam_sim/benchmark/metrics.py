"""ALFRED's evaluation metrics and the paper's exploration measures.

Per episode: success s (all goal conditions met), goal-condition ratio gc = met / total, the
expert's path length L* and the agent's T (steps taken, failed ones included).
- SR = mean of s. GC = sum(met) / sum(total), pooled over episodes (ALFRED's evaluator).
- Path-length weighted: w = min(1, L* / max(T, L*)) = L* / max(T, L*);
  PLW-SR = sum(s * w * L*) / sum(L*), PLW-GC = sum(gc * w * L*) / sum(L*).
- Coverage: distinct (x, y) visited in the exploration phase (mean per task); coverage efficiency:
  coverage / un-augmented exploration steps (mean of the per-task ratios).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class EpisodeScore:
    """What the metrics need from one episode."""

    success: bool
    goal_conditions_met: int
    goal_conditions_total: int
    expert_steps: int
    agent_steps: int
    coverage: int = 0
    policy_steps: int = 0

    def __post_init__(self) -> None:
        if self.goal_conditions_total <= 0:
            raise ValueError('an episode needs at least one goal condition')
        if not 0 <= self.goal_conditions_met <= self.goal_conditions_total:
            raise ValueError(f'met {self.goal_conditions_met} of {self.goal_conditions_total}')
        if self.expert_steps <= 0:
            raise ValueError('the expert path length L* must be positive')
        if self.agent_steps < 0:
            raise ValueError('negative step count')

    @property
    def goal_condition_ratio(self) -> float:
        return self.goal_conditions_met / self.goal_conditions_total

    @property
    def path_weight(self) -> float:
        """L* / max(T, L*): 1 when the agent was no longer than the expert."""
        return self.expert_steps / max(self.agent_steps, self.expert_steps)


def path_weighted(values: Sequence[float], scores: Sequence[EpisodeScore]) -> float:
    """sum(v * w * L*) / sum(L*) over episodes."""
    total = sum(s.expert_steps for s in scores)
    weighted = zip(values, scores, strict=True)
    return sum(v * s.path_weight * s.expert_steps for v, s in weighted) / total


def coverage_efficiency(coverage: int, policy_steps: int) -> float:
    """The paper's coverage efficiency of one exploration phase (0 when it took no steps)."""
    return coverage / policy_steps if policy_steps > 0 else 0.0


def summarise(scores: Iterable[EpisodeScore]) -> dict[str, float | int]:
    """SR, GC, PLW-SR, PLW-GC, coverage and coverage efficiency, as fractions (not percent)."""
    scores = list(scores)
    if not scores:
        return {'episodes': 0}
    successes = [float(s.success) for s in scores]
    ratios = [s.goal_condition_ratio for s in scores]
    return {
        'episodes': len(scores),
        'sr': sum(successes) / len(scores),
        'gc': sum(s.goal_conditions_met for s in scores)
        / sum(s.goal_conditions_total for s in scores),
        'plw_sr': path_weighted(successes, scores),
        'plw_gc': path_weighted(ratios, scores),
        'coverage': sum(s.coverage for s in scores) / len(scores),
        'coverage_efficiency': sum(coverage_efficiency(s.coverage, s.policy_steps)
                                   for s in scores) / len(scores),
    }
