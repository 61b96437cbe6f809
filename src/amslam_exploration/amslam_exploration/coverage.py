"""Coverage metrics of Table 3 (Ablation Studies I).

Coverage: number of distinct ``(x, y)`` positions visited during the exploration phase (the
start included). Coverage efficiency: coverage divided by the number of un-augmented exploration
steps, i.e. the actions the policy itself predicted and that were executed (Stop excluded).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def coverage(positions: Iterable[Sequence[int]]) -> int:
    """Distinct ``(x, y)`` (or map ``(row, col)``) among visited positions/poses."""
    return len({(int(p[0]), int(p[1])) for p in positions})


def coverage_efficiency(n_covered: int, policy_steps: int) -> float:
    """``n_covered / policy_steps`` (0 when there were no policy steps)."""
    return n_covered / policy_steps if policy_steps > 0 else 0.0


class CoverageTracker:
    """Accumulates visited positions and policy steps during one exploration phase."""

    def __init__(self) -> None:
        self.positions: set[tuple[int, int]] = set()
        self.policy_steps = 0
        self.total_steps = 0

    def reset(self) -> None:
        """Clear (new task)."""
        self.positions.clear()
        self.policy_steps = self.total_steps = 0

    def visit(self, pose: Sequence[int]) -> None:
        """The agent is at ``pose`` (only its first two entries are used)."""
        self.positions.add((int(pose[0]), int(pose[1])))

    def record_step(self, injected: bool) -> None:
        """One executed exploration action; ``injected`` ones do not count as policy steps."""
        self.total_steps += 1
        if not injected:
            self.policy_steps += 1

    @property
    def coverage(self) -> int:
        """Distinct positions visited."""
        return len(self.positions)

    @property
    def efficiency(self) -> float:
        """Coverage per un-augmented step."""
        return coverage_efficiency(self.coverage, self.policy_steps)
