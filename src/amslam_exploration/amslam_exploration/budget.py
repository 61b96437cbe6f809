"""Stop conditions of the exploration phase (appendix "Details for Ablation Studies I").

Exploration ends when (1) the policy predicts Stop for the last navigation subgoal, (2) the
number of failed actions reaches ``max_failures`` (4), or (3) the exploration steps, injected
actions included, reach ``max_steps`` (500). Every executed action counts as a step (Stop is not
executed, so it does not); every failed executed action counts as a failure.
"""

from __future__ import annotations

from dataclasses import dataclass

MAX_EXPLORATION_STEPS = 500
MAX_EXPLORATION_FAILURES = 4

STOP_PREDICTED = 'stop'
TOO_MANY_FAILURES = 'failures'
OUT_OF_STEPS = 'steps'


@dataclass
class ExplorationBudget:
    """Counts exploration steps and failures and says why exploration must stop."""

    max_steps: int = MAX_EXPLORATION_STEPS
    max_failures: int = MAX_EXPLORATION_FAILURES
    steps: int = 0
    failures: int = 0
    stop_predicted: bool = False

    def reset(self) -> None:
        """Zero the counters (new task)."""
        self.steps = self.failures = 0
        self.stop_predicted = False

    def record(self, success: bool) -> None:
        """Count one executed action (policy or injected) and whether it succeeded."""
        self.steps += 1
        if not success:
            self.failures += 1

    def record_stop(self) -> None:
        """The policy predicted Stop for the last navigation subgoal."""
        self.stop_predicted = True

    @property
    def stop_reason(self) -> str | None:
        """``'stop'``, ``'failures'``, ``'steps'`` or None while exploration may go on."""
        if self.stop_predicted:
            return STOP_PREDICTED
        if self.failures >= self.max_failures:
            return TOO_MANY_FAILURES
        if self.steps >= self.max_steps:
            return OUT_OF_STEPS
        return None

    @property
    def exhausted(self) -> bool:
        """True when exploration must stop."""
        return self.stop_reason is not None

    @property
    def steps_left(self) -> int:
        """Steps still allowed."""
        return max(0, self.max_steps - self.steps)
